#include "apps/cdf_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace sparseface::apps {
namespace {

constexpr Rgb kAxis{0, 0, 0};
constexpr Rgb kGrid{215, 215, 215};

struct Named {
  Rgb colour;
  const char* name;
};
constexpr Named kPalette[] = {
    {{214, 39, 40}, "red"},     {{31, 119, 180}, "blue"},   {{44, 160, 44}, "green"},
    {{255, 127, 14}, "orange"}, {{148, 103, 189}, "purple"}, {{140, 86, 75}, "brown"},
    {{227, 119, 194}, "pink"},  {{23, 190, 207}, "cyan"},    {{127, 127, 127}, "grey"},
};

}  // namespace

RgbImage::RgbImage(int width, int height)
    : width_(width), height_(height), pixels_(static_cast<std::size_t>(width) * height * 3, 255) {}

void RgbImage::set(int x, int y, const Rgb& c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  std::uint8_t* p = &pixels_[(static_cast<std::size_t>(y) * width_ + x) * 3];
  p[0] = c[0];
  p[1] = c[1];
  p[2] = c[2];
}

void RgbImage::line(int x0, int y0, int x1, int y1, const Rgb& c) {
  // Bresenham: every step moves one pixel along the longer axis.
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    set(x0, y0, c);
    if (x0 == x1 && y0 == y1) return;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

void draw_cdf_axes(RgbImage& image, const CdfPanel& p) {
  const int bottom = p.top + p.height, right = p.left + p.width;
  for (int k = 1; k <= 10; ++k) {
    const int y = bottom - k * p.height / 10;
    image.line(p.left, y, right, y, kGrid);
    image.line(p.left - 5, y, p.left, y, kAxis);
  }
  const int ticks = static_cast<int>(std::floor(p.x_max / p.x_tick + 1e-9));
  for (int k = 1; k <= ticks; ++k) {
    const int x = p.left + static_cast<int>(std::lround(k * p.x_tick / p.x_max * p.width));
    image.line(x, p.top, x, bottom, kGrid);
    image.line(x, bottom, x, bottom + 5, kAxis);
  }
  image.line(p.left, p.top, p.left, bottom, kAxis);
  image.line(p.left, bottom, right, bottom, kAxis);
}

void draw_cdf(RgbImage& image, const CdfPanel& p, std::vector<double> values, std::size_t total, const Rgb& colour) {
  if (total == 0) return;
  std::sort(values.begin(), values.end());
  const int bottom = p.top + p.height;
  auto x_of = [&](double v) { return p.left + static_cast<int>(std::lround(std::min(v, p.x_max) / p.x_max * p.width)); };
  auto y_of = [&](std::size_t count) {
    return bottom - static_cast<int>(std::lround(static_cast<double>(count) / static_cast<double>(total) * p.height));
  };
  // A step curve: flat to each value, then up by one sample.
  int x = p.left, y = bottom;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int nx = x_of(values[i]), ny = y_of(i + 1);
    image.line(x, y, nx, y, colour);
    image.line(nx, y, nx, ny, colour);
    x = nx;
    y = ny;
  }
  image.line(x, y, p.left + p.width, y, colour);
}

Rgb series_colour(std::size_t index) { return kPalette[index % std::size(kPalette)].colour; }
const char* series_colour_name(std::size_t index) { return kPalette[index % std::size(kPalette)].name; }

}  // namespace sparseface::apps
