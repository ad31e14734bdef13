#include "io/colormap.h"

#include <cmath>
#include <cstddef>

namespace sparseface {
namespace {

// Viridis sampled at t = 0, 1/8, ..., 1 (matplotlib's map, as 8-bit sRGB).
// Linear interpolation between nine stops stays within a couple of levels
// of the full 256-entry table, well below what matters for a preview.
constexpr std::array<std::array<std::uint8_t, 3>, 9> kStops = {{
    {0x44, 0x01, 0x54},
    {0x47, 0x2d, 0x7b},
    {0x3b, 0x52, 0x8b},
    {0x2c, 0x72, 0x8e},
    {0x21, 0x90, 0x8c},
    {0x27, 0xad, 0x81},
    {0x5d, 0xc8, 0x63},
    {0xaa, 0xdc, 0x32},
    {0xfd, 0xe7, 0x25},
}};

}  // namespace

std::array<std::uint8_t, 3> viridis(float t) {
  if (!(t > 0.0f)) t = 0.0f;  // also catches NaN
  if (t > 1.0f) t = 1.0f;
  const float position = t * static_cast<float>(kStops.size() - 1);
  const std::size_t low = static_cast<std::size_t>(position);
  if (low + 1 >= kStops.size()) return kStops.back();
  const float frac = position - static_cast<float>(low);
  std::array<std::uint8_t, 3> rgb{};
  for (std::size_t c = 0; c < 3; ++c) {
    const float a = kStops[low][c];
    const float b = kStops[low + 1][c];
    rgb[c] = static_cast<std::uint8_t>(std::lround(a + (b - a) * frac));
  }
  return rgb;
}

}  // namespace sparseface
