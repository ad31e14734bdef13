#include "eval/plot.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>

#include "io/colormap.h"
#include "io/png.h"

namespace sparseface::eval {
namespace {

struct Named {
  Rgb colour;
  const char* name;
};
constexpr Named kPalette[] = {
    {{214, 39, 40}, "red"},      {{31, 119, 180}, "blue"},  {{44, 160, 44}, "green"},  {{255, 127, 14}, "orange"},
    {{148, 103, 189}, "purple"}, {{140, 86, 75}, "brown"},  {{227, 119, 194}, "pink"}, {{23, 190, 207}, "cyan"},
    {{127, 127, 127}, "grey"},   {{188, 189, 34}, "olive"}, {{0, 0, 0}, "black"},      {{26, 42, 108}, "navy"},
};

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTextScale = 0.45;
constexpr double kTitleScale = 0.6;
// The canvas is drawn in RGB order; OpenCV does not mind which.
const cv::Scalar kWhite(255, 255, 255), kBlack(0, 0, 0), kGrey(150, 150, 150), kLight(225, 225, 225);

cv::Scalar scalar(const Rgb& c) { return {double(c[0]), double(c[1]), double(c[2])}; }

Error invalid(const std::string& what) { return Error{ErrorCode::kInvalidArgument, "plot: " + what}; }

// Draws text with its baseline at (x, y) and says where it went.
PixelRect text(cv::Mat& image, const std::string& s, int x, int y, double scale = kTextScale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &baseline);
  cv::putText(image, s, {x, y}, kFont, scale, kBlack, 1, cv::LINE_AA);
  return {x, y - size.height, size.width, size.height + baseline};
}

int text_width(const std::string& s, double scale = kTextScale) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, 1, &baseline).width;
}

// Text read bottom to top, centred on (cx, cy): a y axis's label.
PixelRect vertical_text(cv::Mat& image, const std::string& s, int cx, int cy) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, kTextScale, 1, &baseline);
  cv::Mat strip(size.height + baseline + 4, size.width + 4, image.type(), kWhite);
  cv::putText(strip, s, {2, size.height + 2}, kFont, kTextScale, kBlack, 1, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = std::clamp(cx - turned.cols / 2, 0, image.cols - turned.cols);
  const int y = std::clamp(cy - turned.rows / 2, 0, image.rows - turned.rows);
  turned.copyTo(image(cv::Rect(x, y, turned.cols, turned.rows)));
  return {x, y, turned.cols, turned.rows};
}

std::string tick_label(double v, double tick) {
  if (std::fabs(v) < 1e-9 * tick) v = 0.0;  // no "-0"
  char s[32];
  const int decimals = tick >= 1.0 ? 0 : tick >= 0.1 ? 1 : 2;
  std::snprintf(s, sizeof s, "%.*f", decimals, v);
  return s;
}

// The multiples of the tick within the axis's range.
std::vector<double> tick_values(const Axis& a) {
  std::vector<double> values;
  const auto first = static_cast<long>(std::ceil(a.min / a.tick - 1e-9));
  const auto last = static_cast<long>(std::floor(a.max / a.tick + 1e-9));
  for (long k = first; k <= last; ++k) values.push_back(static_cast<double>(k) * a.tick);
  return values;
}

// A tick below the x axis at column x, and one left of the y axis at row y,
// each with its value.
void x_tick(cv::Mat& image, int x, int bottom, double v, double tick) {
  cv::line(image, {x, bottom}, {x, bottom + 5}, kBlack, 1);
  const std::string s = tick_label(v, tick);
  text(image, s, x - text_width(s) / 2, bottom + 20);
}
void y_tick(cv::Mat& image, int y, int left, double v, double tick) {
  cv::line(image, {left - 5, y}, {left, y}, kBlack, 1);
  const std::string s = tick_label(v, tick);
  text(image, s, left - 9 - text_width(s), y + 5);
}

Status check_axis(const Axis& a, const std::string& where) {
  if (a.label.empty()) return invalid(where + ": an axis without a label");
  if (!(a.max > a.min) || !(a.tick > 0.0)) return invalid(where + ": an axis needs max > min and a positive tick");
  return ok_status();
}

RgbImage to_image(const cv::Mat& m) {
  RgbImage out;
  out.width = m.cols;
  out.height = m.rows;
  out.pixels.assign(m.data, m.data + m.total() * 3);
  return out;
}

// Legend entries in rows across the figure, from (left, top).
int draw_legend(cv::Mat& image, int left, int top, int right, const std::vector<std::pair<std::string, Rgb>>& entries,
                bool bars, PlotLayout* layout) {
  constexpr int kSwatch = 26, kGap = 22, kRow = 22;
  int x = left, y = top;
  for (const auto& [name, colour] : entries) {
    const int w = kSwatch + 6 + text_width(name);
    if (x + w > right && x > left) {
      x = left;
      y += kRow;
    }
    const PixelRect swatch{x, y + 5, kSwatch, bars ? 10 : 3};
    cv::rectangle(image, cv::Rect(swatch.x, swatch.y, swatch.width, swatch.height), scalar(colour), cv::FILLED);
    const PixelRect t = text(image, name, x + kSwatch + 6, y + 14);
    if (layout) {
      layout->legend_swatch.push_back(swatch);
      layout->legend_text.push_back(t);
      layout->legend_colour.push_back(colour);
    }
    x += w + kGap;
  }
  return y + kRow;
}

}  // namespace

Rgb series_colour(std::size_t index) { return kPalette[index % std::size(kPalette)].colour; }
const char* series_colour_name(std::size_t index) { return kPalette[index % std::size(kPalette)].name; }

Series cdf_series(std::string name, Rgb colour, std::vector<double> values, std::size_t total, double x_max) {
  Series s{std::move(name), colour, {}};
  if (total == 0) return s;
  std::sort(values.begin(), values.end());
  // A step curve: flat to each value, then up by one sample.
  double y = 0.0;
  s.points.emplace_back(0.0, 0.0);
  for (std::size_t i = 0; i < values.size() && values[i] <= x_max; ++i) {
    const double x = values[i];
    s.points.emplace_back(x, y);
    y = static_cast<double>(i + 1) / static_cast<double>(total);
    s.points.emplace_back(x, y);
  }
  s.points.emplace_back(x_max, y);
  return s;
}

Result<RgbImage> render(const LineFigure& f, PlotLayout* layout) {
  if (f.title.empty()) return invalid("a figure without a title");
  if (f.panels.empty()) return invalid("a figure without panels");
  std::vector<std::pair<std::string, Rgb>> legend;
  for (const LinePanel& p : f.panels) {
    if (Status s = check_axis(p.x, "panel '" + p.title + "' x"); !s) return s.error();
    if (Status s = check_axis(p.y, "panel '" + p.title + "' y"); !s) return s.error();
    if (p.series.empty()) return invalid("panel '" + p.title + "' has no series");
    for (const Series& s : p.series) {
      if (s.name.empty()) return invalid("panel '" + p.title + "' has an unnamed series");
      const bool known = std::any_of(legend.begin(), legend.end(), [&](const auto& e) { return e.first == s.name; });
      if (!known) legend.emplace_back(s.name, s.colour);
    }
  }

  constexpr int kPanelWidth = 460, kPanelHeight = 330;
  constexpr int kLeft = 80, kRight = 30, kTop = 70, kBelow = 62;
  const int panels = static_cast<int>(f.panels.size());
  const int width = panels * (kLeft + kPanelWidth + kRight);
  const int legend_rows = 1 + static_cast<int>(legend.size()) / 5;
  const int height = kTop + kPanelHeight + kBelow + legend_rows * 22 + 16;
  cv::Mat image(height, width, CV_8UC3, kWhite);
  PlotLayout local;
  PlotLayout& l = layout ? *layout : local;
  l = PlotLayout{};
  l.title = text(image, f.title, 12, 28, kTitleScale);

  for (int k = 0; k < panels; ++k) {
    const LinePanel& p = f.panels[static_cast<std::size_t>(k)];
    const int left = k * (kLeft + kPanelWidth + kRight) + kLeft, top = kTop;
    const int right = left + kPanelWidth, bottom = top + kPanelHeight;
    const auto px = [&](double v) {
      return left + static_cast<int>(
                        std::lround((std::clamp(v, p.x.min, p.x.max) - p.x.min) / (p.x.max - p.x.min) * kPanelWidth));
    };
    const auto py = [&](double v) {
      return bottom - static_cast<int>(std::lround((std::clamp(v, p.y.min, p.y.max) - p.y.min) / (p.y.max - p.y.min) *
                                                   kPanelHeight));
    };
    // Grid and ticks with their values.
    for (double v : tick_values(p.x)) {
      cv::line(image, {px(v), top}, {px(v), bottom}, kLight, 1);
      x_tick(image, px(v), bottom, v, p.x.tick);
    }
    for (double v : tick_values(p.y)) {
      cv::line(image, {left, py(v)}, {right, py(v)}, kLight, 1);
      y_tick(image, py(v), left, v, p.y.tick);
    }
    cv::rectangle(image, cv::Point(left, top), cv::Point(right, bottom), kBlack, 1);
    for (const Series& s : p.series) {
      for (std::size_t i = 1; i < s.points.size(); ++i) {
        cv::line(image, {px(s.points[i - 1].first), py(s.points[i - 1].second)},
                 {px(s.points[i].first), py(s.points[i].second)}, scalar(s.colour), 2, cv::LINE_8);
      }
    }
    l.panel_titles.push_back(text(image, p.title, left, top - 12, 0.5));
    l.x_labels.push_back(text(image, p.x.label, left + (kPanelWidth - text_width(p.x.label)) / 2, bottom + 44));
    l.y_labels.push_back(vertical_text(image, p.y.label, left - 62, top + kPanelHeight / 2));
  }
  draw_legend(image, kLeft, kTop + kPanelHeight + kBelow, width - kRight, legend, false, &l);
  return to_image(image);
}

Result<RgbImage> render(const BarChart& chart, PlotLayout* layout) {
  std::size_t bars = 0;
  for (const BarGroup& g : chart.groups) bars += g.bars.size();
  if (chart.title.empty()) return invalid("a bar chart without a title");
  if (chart.axis.empty()) return invalid("a bar chart without an axis label");
  if (bars == 0) return invalid("a bar chart without bars");
  if (!(chart.axis_max > 0.0)) return invalid("a bar chart's axis must be positive");

  constexpr int kWidth = 1100, kLabelWidth = 330, kTextWidth = 250, kRowHeight = 22, kTitleHeight = 44;
  constexpr int kGroupGap = 30;
  const int plot_left = kLabelWidth, plot_width = kWidth - kLabelWidth - kTextWidth;
  const int height = kTitleHeight + static_cast<int>(chart.groups.size()) * (kRowHeight + kGroupGap) +
                     static_cast<int>(bars) * kRowHeight + 50 + 30;
  cv::Mat image(height, kWidth, CV_8UC3, kWhite);
  PlotLayout local;
  PlotLayout& l = layout ? *layout : local;
  l = PlotLayout{};
  l.title = text(image, chart.title, 10, 28, kTitleScale);
  const auto x_of = [&](double v) {
    return plot_left + static_cast<int>(std::lround(std::clamp(v / chart.axis_max, 0.0, 1.0) * plot_width));
  };
  // Ours blue, theirs orange, the rest grey.
  const Rgb kind_colour[3] = {{30, 110, 180}, {240, 140, 40}, {160, 160, 160}};

  int y = kTitleHeight;
  const int plot_top = y;
  struct Label {
    std::string text;
    int x, y;
  };
  std::vector<Label> bar_texts;  // drawn last, over the lines
  bool kind_used[3] = {false, false, false};
  for (const BarGroup& g : chart.groups) {
    y += kGroupGap - 8;
    l.panel_titles.push_back(text(image, g.title, 10, y, 0.5));
    y += 8;
    for (const Bar& b : g.bars) {
      const int top = y + 3, bottom = y + kRowHeight - 3;
      l.y_labels.push_back(text(image, b.label, 20, y + kRowHeight - 7));
      const int x1 = x_of(b.value);
      const int kind = static_cast<int>(b.kind);
      kind_used[kind] = true;
      cv::rectangle(image, cv::Point(plot_left, top), cv::Point(std::max(x1, plot_left + 1), bottom),
                    scalar(kind_colour[kind]), cv::FILLED);
      std::string t = b.text;
      if (b.value > chart.axis_max) t = ">> " + t;  // clipped at the edge
      bar_texts.push_back({t, x1 + 6, y + kRowHeight - 7});
      y += kRowHeight;
    }
  }
  const int plot_bottom = y + 4;
  // The axis: ticks every 0.25 of the unit, labelled every 0.5, the reference line on top.
  for (double v = 0.0; v <= chart.axis_max + 1e-9; v += 0.25) {
    const int x = x_of(v);
    const bool whole = std::fabs(v - std::round(v)) < 1e-9;
    cv::line(image, {x, plot_top}, {x, plot_bottom}, whole ? kGrey : kLight, 1);
    if (std::fabs(v * 2 - std::round(v * 2)) < 1e-9) text(image, tick_label(v, 0.5), x - 10, plot_bottom + 16);
  }
  if (chart.reference > 0.0) {
    const int x = x_of(chart.reference);
    cv::line(image, {x, plot_top}, {x, plot_bottom}, kBlack, 2);
  }
  l.x_labels.push_back(text(image, chart.axis, plot_left, plot_bottom + 36));
  for (const Label& b : bar_texts) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(b.text, kFont, kTextScale, 1, &baseline);
    cv::rectangle(image, cv::Point(b.x - 2, b.y - size.height - 2), cv::Point(b.x + size.width + 2, b.y + baseline),
                  kWhite, cv::FILLED);
    text(image, b.text, b.x, b.y);
  }
  std::vector<std::pair<std::string, Rgb>> legend;
  for (int k = 0; k < 3; ++k)
    if (kind_used[k]) legend.emplace_back(chart.kind_names[static_cast<std::size_t>(k)], kind_colour[k]);
  draw_legend(image, plot_left, plot_bottom + 48, kWidth - 10, legend, true, &l);
  return to_image(image);
}

Result<RgbImage> render(const ImageFigure& f, PlotLayout* layout) {
  if (f.title.empty()) return invalid("an image without a title");
  if (f.image.width <= 0 || f.image.height <= 0 ||
      f.image.pixels.size() != static_cast<std::size_t>(f.image.width) * f.image.height * 3) {
    return invalid("an image whose pixels do not match its size");
  }
  if (Status s = check_axis(f.x, "image x"); !s) return s.error();
  if (Status s = check_axis(f.y, "image y"); !s) return s.error();
  if (f.legend.empty() && !f.colour_bar) return invalid("an image without a legend or colour bar");
  for (const auto& [name, colour] : f.legend)
    if (name.empty()) return invalid("an image with an unnamed legend entry");

  // Small maps are shown at twice their size, so that their ticks and text fit.
  const int scale = f.image.width < 400 ? 2 : 1;
  const int w = f.image.width * scale, h = f.image.height * scale;
  constexpr int kLeft = 80, kRight = 30, kTop = 50, kBelow = 62;
  const int width = std::max(kLeft + w + kRight, 520);
  const int legend_rows = 1 + static_cast<int>(f.legend.size()) / 4;
  const int height = kTop + h + kBelow + legend_rows * 22 + (f.colour_bar ? 68 : 0) + 10;
  cv::Mat image(height, width, CV_8UC3, kWhite);
  PlotLayout local;
  PlotLayout& l = layout ? *layout : local;
  l = PlotLayout{};
  l.title = text(image, f.title, 12, 30, kTitleScale);

  const cv::Mat source(f.image.height, f.image.width, CV_8UC3, const_cast<std::uint8_t*>(f.image.pixels.data()));
  cv::Mat shown;
  cv::resize(source, shown, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  const int left = kLeft, top = kTop, bottom = top + h;
  shown.copyTo(image(cv::Rect(left, top, w, h)));
  cv::rectangle(image, cv::Point(left - 1, top - 1), cv::Point(left + w, bottom), kBlack, 1);
  // Ticks along the bottom (x, left to right) and the left (y, top to bottom).
  for (double v : tick_values(f.x))
    x_tick(image, left + static_cast<int>(std::lround((v - f.x.min) / (f.x.max - f.x.min) * w)), bottom, v, f.x.tick);
  for (double v : tick_values(f.y))
    y_tick(image, top + static_cast<int>(std::lround((v - f.y.min) / (f.y.max - f.y.min) * h)), left, v, f.y.tick);
  l.x_labels.push_back(text(image, f.x.label, left + (w - text_width(f.x.label)) / 2, bottom + 44));
  l.y_labels.push_back(vertical_text(image, f.y.label, left - 62, top + h / 2));
  int y = bottom + kBelow;
  if (!f.legend.empty()) y = draw_legend(image, left, y, width - kRight, f.legend, true, &l);
  if (f.colour_bar) {
    // near (left) to far (right), as colorize_depth maps them.
    constexpr int kBarHeight = 12;
    const int bar_width = std::min(w, 300);
    l.legend_text.push_back(text(image, f.colour_bar->label, left, y + 12));
    y += 18;
    for (int x = 0; x < bar_width; ++x) {
      const auto c = viridis(1.0f - static_cast<float>(x) / static_cast<float>(bar_width - 1));
      cv::line(image, {left + x, y + 4}, {left + x, y + 4 + kBarHeight}, scalar({c[0], c[1], c[2]}), 1);
    }
    cv::rectangle(image, cv::Point(left, y + 4), cv::Point(left + bar_width, y + 4 + kBarHeight), kBlack, 1);
    char ends[64];
    std::snprintf(ends, sizeof ends, "%.1f", f.colour_bar->near);
    text(image, ends, left, y + 34);
    std::snprintf(ends, sizeof ends, "%.1f", f.colour_bar->far);
    text(image, ends, left + bar_width - text_width(ends), y + 34);
    l.legend_swatch.push_back({left, y + 4, bar_width, kBarHeight});
    l.legend_colour.push_back({0, 0, 0});
  }
  return to_image(image);
}

namespace {

template <typename Figure>
Status write_figure(const std::filesystem::path& path, const Figure& figure) {
  Result<RgbImage> image = render(figure);
  if (!image) return image.error();
  return write_png_rgb8(path, image->width, image->height, std::span<const std::uint8_t>(image->pixels));
}

}  // namespace

Status write_png(const std::filesystem::path& path, const LineFigure& figure) { return write_figure(path, figure); }
Status write_png(const std::filesystem::path& path, const BarChart& chart) { return write_figure(path, chart); }
Status write_png(const std::filesystem::path& path, const ImageFigure& figure) { return write_figure(path, figure); }

}  // namespace sparseface::eval
