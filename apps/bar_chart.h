// Horizontal bar charts as PNG (OpenCV draws, io/png.h writes): groups of
// labelled bars on one axis, a reference line, each bar's own text at its
// end. For figures people compare at a glance, as bench nn's per-network
// times against oneDNN.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/result.h"

namespace sparseface::apps {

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
  std::string axis;              // what the values are
  double axis_max = 2.0;         // the right edge
  double reference = 1.0;        // a vertical line (none if <= 0)
  std::vector<BarGroup> groups;
};

// kInvalidArgument for a chart without bars or a non-positive axis_max; the
// PNG writer's errors otherwise.
Status write_bar_chart_png(const std::filesystem::path& path, const BarChart& chart);

}  // namespace sparseface::apps
