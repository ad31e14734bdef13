// Cumulative distribution curves drawn into an RGB image: axes, ticks and a
// polyline per series (no text: the caller prints which colour is which).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace sparseface::apps {

using Rgb = std::array<std::uint8_t, 3>;

struct CdfPanel {
  int left = 0, top = 0, width = 0, height = 0;  // plot area in the image, pixels
  double x_max = 5.0;                            // x from 0 to x_max; larger values clip at the right edge
  double x_tick = 1.0;
};

class RgbImage {
 public:
  RgbImage(int width, int height);
  int width() const { return width_; }
  int height() const { return height_; }
  std::span<const std::uint8_t> pixels() const { return pixels_; }
  void set(int x, int y, const Rgb& c);
  void line(int x0, int y0, int x1, int y1, const Rgb& c);

 private:
  int width_, height_;
  std::vector<std::uint8_t> pixels_;
};

// Axes with ticks every x_tick along x and every 0.1 along y.
void draw_cdf_axes(RgbImage& image, const CdfPanel& panel);
// The empirical CDF of `values` over `total` samples (values missing from
// `values`, such as errors, keep the curve below 1).
void draw_cdf(RgbImage& image, const CdfPanel& panel, std::vector<double> values, std::size_t total, const Rgb& colour);

// A palette of distinct colours, cycled.
Rgb series_colour(std::size_t index);
const char* series_colour_name(std::size_t index);

}  // namespace sparseface::apps
