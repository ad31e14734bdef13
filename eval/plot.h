// The plots the tools write as PNG, in one module: line figures (panels of
// curves, such as error CDFs) and horizontal bar charts. Every figure has a
// title, axes labelled with their units and a legend naming each series, by
// construction: render() refuses a figure without them. Pictures of data
// (ImageFigure) get the same frame. OpenCV draws, io/png.h writes.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/result.h"

namespace sparseface::eval {

using Rgb = std::array<std::uint8_t, 3>;

// A palette of distinct colours, cycled, and their names for text output.
Rgb series_colour(std::size_t index);
const char* series_colour_name(std::size_t index);

struct Series {
  std::string name;  // the legend's entry
  Rgb colour{0, 0, 0};
  std::vector<std::pair<double, double>> points;  // a polyline in axis units; clipped to the panel
};

// The empirical CDF of `values` over `total` samples as a step curve from 0
// to x_max; values missing from `values` (a method's errors, say) keep the
// curve below 1, and so do values past x_max: the curve's height at the
// right edge is the share of samples within x_max.
Series cdf_series(std::string name, Rgb colour, std::vector<double> values, std::size_t total, double x_max);

struct Axis {
  std::string label;  // what and in which unit, e.g. "rotation error (degrees)"
  double min = 0.0, max = 1.0;
  double tick = 0.1;  // grid and labels every tick
};

struct LinePanel {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
};

// Panels side by side under one title, one legend for all (each series name
// once, in order of first appearance).
struct LineFigure {
  std::string title;
  std::vector<LinePanel> panels;
};

enum class BarKind { kOurs, kTheirs, kOther };

struct Bar {
  std::string label;  // left of the bar
  double value = 0;   // on the axis; beyond axis_max it is drawn to the edge, marked clipped
  std::string text;   // after the bar (its figures)
  BarKind kind = BarKind::kOther;
};

struct BarGroup {
  std::string title;
  std::vector<Bar> bars;
};

struct BarChart {
  std::string title;
  std::string axis;        // what the values are, with their unit
  double axis_max = 2.0;   // the right edge
  double reference = 1.0;  // a vertical line (none if <= 0)
  std::vector<BarGroup> groups;
  // The legend's names for the bar kinds (ours, theirs, other).
  std::array<std::string, 3> kind_names{"ours", "reference", "other"};
};

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // row-major RGB
};

// A depth colour scale (io/colormap.h's viridis, near = yellow): the
// values at its two ends, with their label.
struct ColourBar {
  std::string label;  // e.g. "depth relative to the centre (mm)"
  double near = 0.0, far = 1.0;
};

// A picture of data (an IR frame, a depth or coordinate map) with its title,
// its extent along labelled axes (x left to right, y top to bottom, as the
// camera's axes point), a legend of what the marks and colours mean and,
// for depth, the colour bar.
struct ImageFigure {
  std::string title;
  RgbImage image;
  Axis x, y;
  std::vector<std::pair<std::string, Rgb>> legend;
  std::optional<ColourBar> colour_bar;
};

struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
};

// Where render() put the text, for tests and for anyone placing more on top.
struct PlotLayout {
  PixelRect title;
  std::vector<PixelRect> panel_titles, x_labels, y_labels;
  std::vector<PixelRect> legend_text;  // one per legend entry
  std::vector<PixelRect> legend_swatch;
  std::vector<Rgb> legend_colour;
};

// kInvalidArgument for a figure without a title, an axis without a label or
// range, a panel without series, an unnamed series, or a chart without bars.
Result<RgbImage> render(const LineFigure& figure, PlotLayout* layout = nullptr);
Result<RgbImage> render(const BarChart& chart, PlotLayout* layout = nullptr);
// Also kInvalidArgument for an empty image or pixels that do not match its size.
Result<RgbImage> render(const ImageFigure& figure, PlotLayout* layout = nullptr);

// render() and write the PNG.
Status write_png(const std::filesystem::path& path, const LineFigure& figure);
Status write_png(const std::filesystem::path& path, const BarChart& chart);
Status write_png(const std::filesystem::path& path, const ImageFigure& figure);

}  // namespace sparseface::eval
