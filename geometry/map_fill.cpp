#include "geometry/map_fill.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>

namespace sparseface {
namespace {

// Half-open pixel rectangle [row0, row1) x [col0, col1).
struct Rect {
  int row0 = 0, row1 = 0, col0 = 0, col1 = 0;
  bool empty() const { return row0 >= row1 || col0 >= col1; }
};

// The bounding rectangle of the measured pixels, and which rows hold any.
Rect measured_bounds(int width, int height, std::span<const std::uint8_t> measured,
                     std::vector<std::uint8_t>& row_has_sample) {
  Rect r{height, 0, width, 0};
  row_has_sample.assign(static_cast<std::size_t>(height), 0);
  for (int row = 0; row < height; ++row) {
    const std::uint8_t* line = measured.data() + static_cast<std::ptrdiff_t>(row) * width;
    for (int col = 0; col < width; ++col) {
      if (line[col] == 0) continue;
      row_has_sample[static_cast<std::size_t>(row)] = 1;
      r.row0 = std::min(r.row0, row);
      r.row1 = std::max(r.row1, row + 1);
      r.col0 = std::min(r.col0, col);
      r.col1 = std::max(r.col1, col + 1);
    }
  }
  return r;
}

// Taps exp(-k^2 / (2 sigma^2)) for k = -radius..radius, scaled to sum to 1.
void make_kernel(float sigma_px, int radius, std::vector<float>& kernel) {
  kernel.resize(static_cast<std::size_t>(2 * radius + 1));
  float sum = 0.0f;
  for (int k = -radius; k <= radius; ++k) {
    const float t = static_cast<float>(k) / sigma_px;
    const float tap = radius == 0 ? 1.0f : std::exp(-0.5f * t * t);
    kernel[static_cast<std::size_t>(k + radius)] = tap;
    sum += tap;
  }
  for (float& tap : kernel) tap /= sum;
}

// The kernel radius for sigma_px: 3 sigma (the tail beyond holds 0.3% of the
// weight), 0 for a sigma that is not positive, capped at the map's size.
int kernel_radius(float sigma_px, int width, int height) {
  if (!(sigma_px > 0.0f) || !std::isfinite(sigma_px)) return 0;
  return static_cast<int>(std::min(std::ceil(3.0f * sigma_px), static_cast<float>(std::max(width, height))));
}

// What one separable Gaussian pass needs: the geometry of the work and the
// scratch it runs in.
struct BlurPlan {
  int width = 0;
  Rect region;  // samples' bounds grown by the radius, clipped to the map
  Rect bounds;  // the samples' bounds
  int radius = 0;
  std::span<const float> kernel;
  std::span<const std::uint8_t> row_has_sample;
  std::span<float> rows;  // horizontal results, one plane
  std::span<float> line;  // one output row of the vertical pass
};

// G * (m v) inside plan.region, handed out one row at a time as
// emit_row(row, line) with line[j] the value at column region.col0 + j
// (v = 1 when `values` is empty: the blurred indicator). Zero padding at the
// region's border is exact: outside it there are no samples.
//
// The input is sparse (about one pixel in 20 holds a sample), so the
// horizontal pass scatters the taps of each sample into its row, costing
// samples x taps, and the vertical pass adds only the rows that hold samples,
// whole rows at a time (contiguous, so the compiler vectorises it).
template <class EmitRow>
void blur_samples(std::span<const float> values, std::span<const std::uint8_t> measured, const BlurPlan& plan,
                  EmitRow&& emit_row) {
  const Rect& region = plan.region;
  const int r = plan.radius;
  const int region_width = region.col1 - region.col0;
  for (int row = plan.bounds.row0; row < plan.bounds.row1; ++row) {
    if (plan.row_has_sample[static_cast<std::size_t>(row)] == 0) continue;
    const std::ptrdiff_t base = static_cast<std::ptrdiff_t>(row) * plan.width;
    float* out = plan.rows.data() + base;
    std::fill(out + region.col0, out + region.col1, 0.0f);
    for (int col = plan.bounds.col0; col < plan.bounds.col1; ++col) {
      const std::size_t i = static_cast<std::size_t>(base + col);
      if (measured[i] == 0) continue;
      const float v = values.empty() ? 1.0f : values[i];
      const int k0 = std::max(-r, region.col0 - col), k1 = std::min(r, region.col1 - 1 - col);
      for (int k = k0; k <= k1; ++k) out[col + k] += plan.kernel[static_cast<std::size_t>(k + r)] * v;
    }
  }
  float* line = plan.line.data();
  for (int row = region.row0; row < region.row1; ++row) {
    std::fill(line, line + region_width, 0.0f);
    const int k0 = std::max(-r, plan.bounds.row0 - row), k1 = std::min(r, plan.bounds.row1 - 1 - row);
    for (int k = k0; k <= k1; ++k) {
      const int source = row + k;
      if (plan.row_has_sample[static_cast<std::size_t>(source)] == 0) continue;
      const float tap = plan.kernel[static_cast<std::size_t>(k + r)];
      const float* in = plan.rows.data() + static_cast<std::ptrdiff_t>(source) * plan.width + region.col0;
      for (int j = 0; j < region_width; ++j) line[j] += tap * in[j];
    }
    emit_row(row, std::span<const float>(line, static_cast<std::size_t>(region_width)));
  }
}

}  // namespace

void fill_unmeasured(int width, int height, float pixel_mm, const FillOptions& options,
                     std::span<const std::uint8_t> measured, std::span<const std::span<float>> channels,
                     std::span<std::uint8_t> mask, FillScratch& scratch) {
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  assert(measured.size() == pixels && mask.size() == pixels);
  for ([[maybe_unused]] const std::span<float>& channel : channels) assert(channel.size() == pixels);

  // Start from "only the measured pixels are valid" and add the filled ones.
  std::copy(measured.begin(), measured.end(), mask.begin());
  for (const std::span<float>& channel : channels) {
    for (std::size_t i = 0; i < pixels; ++i) {
      if (measured[i] == 0) channel[i] = 0.0f;
    }
  }

  const float sigma_px = options.sigma_mm / pixel_mm;
  const int radius = kernel_radius(sigma_px, width, height);
  const Rect bounds = measured_bounds(width, height, measured, scratch.row_has_sample);
  if (!options.fill || radius == 0 || bounds.empty()) return;

  make_kernel(sigma_px, radius, scratch.kernel);
  scratch.weight.resize(pixels);
  scratch.rows.resize(pixels);
  scratch.line.resize(static_cast<std::size_t>(width));
  BlurPlan plan;
  plan.width = width;
  plan.bounds = bounds;
  plan.region = {std::max(0, bounds.row0 - radius), std::min(height, bounds.row1 + radius),
                 std::max(0, bounds.col0 - radius), std::min(width, bounds.col1 + radius)};
  plan.radius = radius;
  plan.kernel = scratch.kernel;
  plan.row_has_sample = scratch.row_has_sample;
  plan.rows = scratch.rows;
  plan.line = scratch.line;
  const int col0 = plan.region.col0;
  const auto at = [width](int row, int col) {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + static_cast<std::size_t>(col);
  };

  // Weight: the blurred indicator; valid where it reaches min_support of what
  // a full neighbourhood (one sample per spacing^2) gives on average.
  const float full_weight = (pixel_mm / options.sample_spacing_mm) * (pixel_mm / options.sample_spacing_mm);
  const float min_weight = options.min_support * full_weight;
  blur_samples({}, measured, plan, [&](int row, std::span<const float> line) {
    for (std::size_t j = 0; j < line.size(); ++j) {
      const std::size_t i = at(row, col0 + static_cast<int>(j));
      scratch.weight[i] = line[j];
      // weight > 0 keeps 0/0 out even when min_support is 0.
      if (measured[i] == 0 && line[j] >= min_weight && line[j] > 0.0f) mask[i] = 1;
    }
  });

  for (const std::span<float>& channel : channels) {
    blur_samples(channel, measured, plan, [&](int row, std::span<const float> line) {
      for (std::size_t j = 0; j < line.size(); ++j) {
        const std::size_t i = at(row, col0 + static_cast<int>(j));
        if (mask[i] != 0 && measured[i] == 0) channel[i] = line[j] / scratch.weight[i];
      }
    });
  }
}

}  // namespace sparseface
