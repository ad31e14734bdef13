#include "io/colorize.h"

#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <limits>

#include "io/colormap.h"

namespace sparseface {
namespace {

bool sizes_fit(int width, int height, std::size_t size) {
  return width > 0 && height > 0 && size == static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
}

struct Range {
  float min = std::numeric_limits<float>::infinity();
  float max = -std::numeric_limits<float>::infinity();
  void add(float v) {
    if (v < min) min = v;
    if (v > max) max = v;
  }
};

// Which pixels count: masked in and finite in every given channel.
std::vector<bool> valid_pixels(std::span<const std::uint8_t> mask,
                               std::initializer_list<std::span<const float>> channels) {
  std::vector<bool> valid(mask.size());
  for (std::size_t i = 0; i < mask.size(); ++i) {
    bool ok = mask[i] != 0;
    for (const auto& channel : channels) ok = ok && std::isfinite(channel[i]);
    valid[i] = ok;
  }
  return valid;
}

Range masked_range(std::span<const float> values, const std::vector<bool>& valid) {
  Range range;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (valid[i]) range.add(values[i]);
  }
  return range;
}

std::uint8_t stretch(float v, const Range& range) {
  const float span = range.max - range.min;
  if (!(span > 0.0f)) return 128;
  return static_cast<std::uint8_t>(std::lround(255.0f * (v - range.min) / span));
}

}  // namespace

std::vector<std::uint8_t> colorize_depth(std::span<const float> depth, std::span<const std::uint8_t> mask, int width,
                                         int height) {
  if (!sizes_fit(width, height, depth.size()) || mask.size() != depth.size()) return {};
  const std::vector<bool> valid = valid_pixels(mask, {depth});
  const Range range = masked_range(depth, valid);
  const float span = range.max - range.min;

  std::vector<std::uint8_t> rgb(depth.size() * 3, 0);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (!valid[i]) continue;
    // Near (small depth) maps to the warm end of the colormap.
    const float t = span > 0.0f ? (range.max - depth[i]) / span : 1.0f;
    const auto color = viridis(t);
    for (std::size_t c = 0; c < 3; ++c) rgb[3 * i + c] = color[c];
  }
  return rgb;
}

std::vector<std::uint8_t> colorize_coordinates(std::span<const float> x, std::span<const float> y,
                                               std::span<const float> z, std::span<const std::uint8_t> mask, int width,
                                               int height) {
  if (!sizes_fit(width, height, x.size()) || y.size() != x.size() || z.size() != x.size() || mask.size() != x.size()) {
    return {};
  }
  const std::vector<bool> valid = valid_pixels(mask, {x, y, z});
  const Range rx = masked_range(x, valid);
  const Range ry = masked_range(y, valid);
  const Range rz = masked_range(z, valid);

  std::vector<std::uint8_t> rgb(x.size() * 3, 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!valid[i]) continue;
    rgb[3 * i + 0] = stretch(x[i], rx);
    rgb[3 * i + 1] = stretch(y[i], ry);
    rgb[3 * i + 2] = stretch(z[i], rz);
  }
  return rgb;
}

}  // namespace sparseface
