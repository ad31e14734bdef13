#include "apps/bar_chart.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>

#include "io/png.h"

namespace sparseface::apps {
namespace {

constexpr int kWidth = 1100;
constexpr int kLabelWidth = 330;  // left of the axis
constexpr int kTextWidth = 250;   // right of the axis, for the last bar's text
constexpr int kRowHeight = 22;
constexpr int kTitleHeight = 44;
constexpr int kGroupGap = 30;
constexpr double kFontScale = 0.45;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

const cv::Scalar kBlack(0, 0, 0), kGrey(150, 150, 150), kLight(225, 225, 225);

// BGR: ours blue, theirs orange, the rest grey.
cv::Scalar colour(BarKind kind) {
  switch (kind) {
    case BarKind::kOurs: return {180, 110, 30};
    case BarKind::kTheirs: return {40, 140, 240};
    case BarKind::kOther: return {160, 160, 160};
  }
  return kGrey;
}

void text(cv::Mat& image, const std::string& s, int x, int y, double scale = kFontScale, int thickness = 1) {
  cv::putText(image, s, {x, y}, kFont, scale, kBlack, thickness, cv::LINE_AA);
}

// Text on a white box, over the grid and the reference line.
void boxed_text(cv::Mat& image, const std::string& s, int x, int y) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, kFontScale, 1, &baseline);
  cv::rectangle(image, cv::Point(x - 2, y - size.height - 2), cv::Point(x + size.width + 2, y + baseline),
                cv::Scalar(255, 255, 255), cv::FILLED);
  text(image, s, x, y);
}

}  // namespace

Status write_bar_chart_png(const std::filesystem::path& path, const BarChart& chart) {
  std::size_t bars = 0;
  for (const BarGroup& g : chart.groups) bars += g.bars.size();
  if (bars == 0) return Error{ErrorCode::kInvalidArgument, "bar chart: no bars"};
  if (!(chart.axis_max > 0.0)) return Error{ErrorCode::kInvalidArgument, "bar chart: the axis must be positive"};

  const int plot_left = kLabelWidth, plot_width = kWidth - kLabelWidth - kTextWidth;
  const int height = kTitleHeight + static_cast<int>(chart.groups.size()) * (kRowHeight + kGroupGap) +
                     static_cast<int>(bars) * kRowHeight + 50;
  cv::Mat image(height, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  text(image, chart.title, 10, 28, 0.6, 1);
  const auto x_of = [&](double v) {
    return plot_left + static_cast<int>(std::lround(std::clamp(v / chart.axis_max, 0.0, 1.0) * plot_width));
  };

  int y = kTitleHeight;
  const int plot_top = y;
  struct Label {
    std::string text;
    int x, y;
  };
  std::vector<Label> bar_texts;  // drawn last, over the lines
  for (const BarGroup& g : chart.groups) {
    y += kGroupGap - 8;
    text(image, g.title, 10, y, 0.5, 1);
    y += 8;
    for (const Bar& b : g.bars) {
      const int top = y + 3, bottom = y + kRowHeight - 3;
      text(image, b.label, 20, y + kRowHeight - 7);
      const int x1 = x_of(b.value);
      cv::rectangle(image, cv::Point(plot_left, top), cv::Point(std::max(x1, plot_left + 1), bottom), colour(b.kind),
                    cv::FILLED);
      std::string t = b.text;
      if (b.value > chart.axis_max) t = ">> " + t;  // clipped at the edge
      bar_texts.push_back({t, x1 + 6, y + kRowHeight - 7});
      y += kRowHeight;
    }
  }
  const int plot_bottom = y + 4;
  // The axis: ticks every 0.25 of the unit, the reference line on top.
  for (double v = 0.0; v <= chart.axis_max + 1e-9; v += 0.25) {
    const int x = x_of(v);
    const bool whole = std::fabs(v - std::round(v)) < 1e-9;
    cv::line(image, {x, plot_top}, {x, plot_bottom}, whole ? kGrey : kLight, 1);
    if (std::fabs(v * 2 - std::round(v * 2)) < 1e-9) {
      char label[16];
      std::snprintf(label, sizeof label, "%.1f", v);
      text(image, label, x - 10, plot_bottom + 16);
    }
  }
  if (chart.reference > 0.0) {
    const int x = x_of(chart.reference);
    cv::line(image, {x, plot_top}, {x, plot_bottom}, kBlack, 2);
  }
  text(image, chart.axis, plot_left, plot_bottom + 36);
  for (const Label& l : bar_texts) boxed_text(image, l.text, l.x, l.y);

  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  return write_png_rgb8(path, rgb.cols, rgb.rows,
                        std::span<const std::uint8_t>(rgb.data, static_cast<std::size_t>(rgb.total() * 3)));
}

}  // namespace sparseface::apps
