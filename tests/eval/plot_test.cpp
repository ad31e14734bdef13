// The plot module: every figure carries its title, axis labels and a legend
// entry per series, drawn where the layout says (ink inside each text
// rectangle, the series' colour in its swatch), and refuses a figure that
// lacks any of them. Also the PNG as a file, and the CDF's shape.
#include "eval/plot.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "common/file_bytes.h"
#include "common/scratch_dir.h"

namespace sparseface::eval {
namespace {

// Share of the rectangle's pixels that are dark (text is black on white).
double ink(const RgbImage& image, const PixelRect& r) {
  std::size_t dark = 0, all = 0;
  for (int y = r.y; y < r.y + r.height; ++y) {
    for (int x = r.x; x < r.x + r.width; ++x) {
      if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
      const std::uint8_t* p = &image.pixels[(static_cast<std::size_t>(y) * image.width + x) * 3];
      ++all;
      dark += p[0] < 128 && p[1] < 128 && p[2] < 128;
    }
  }
  return all ? static_cast<double>(dark) / static_cast<double>(all) : 0.0;
}

bool inside(const RgbImage& image, const PixelRect& r) {
  return r.width > 0 && r.height > 0 && r.x >= 0 && r.y >= 0 && r.x + r.width <= image.width &&
         r.y + r.height <= image.height;
}

Rgb pixel(const RgbImage& image, int x, int y) {
  const std::uint8_t* p = &image.pixels[(static_cast<std::size_t>(y) * image.width + x) * 3];
  return {p[0], p[1], p[2]};
}

void expect_text(const RgbImage& image, const PixelRect& r, const char* what) {
  EXPECT_TRUE(inside(image, r)) << what;
  // A line of Hershey text inks a few percent of its box or more; an empty box none.
  EXPECT_GT(ink(image, r), 0.03) << what;
}

LineFigure two_panel_figure() {
  LineFigure f;
  f.title = "Registration errors (test)";
  for (const char* name : {"Rotation", "Translation"}) {
    LinePanel p{name, {"error (degrees)", 0.0, 5.0, 1.0}, {"share of pairs", 0.0, 1.0, 0.1}, {}};
    p.series.push_back(cdf_series("method a", series_colour(0), {0.1, 0.2, 0.3, 4.0}, 5, 5.0));
    p.series.push_back(cdf_series("method b", series_colour(1), {1.0, 2.0, 9.0}, 5, 5.0));
    f.panels.push_back(p);
  }
  return f;
}

TEST(Plot, LineFigureDrawsTitleAxisLabelsAndALegendEntryPerSeries) {
  PlotLayout layout;
  Result<RgbImage> image = render(two_panel_figure(), &layout);
  ASSERT_TRUE(image) << image.error().message;
  expect_text(*image, layout.title, "title");
  ASSERT_EQ(layout.x_labels.size(), 2u);
  ASSERT_EQ(layout.y_labels.size(), 2u);
  ASSERT_EQ(layout.panel_titles.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    expect_text(*image, layout.x_labels[k], "x label");
    expect_text(*image, layout.y_labels[k], "y label");
    expect_text(*image, layout.panel_titles[k], "panel title");
    // A y label reads bottom to top: taller than wide.
    EXPECT_GT(layout.y_labels[k].height, layout.y_labels[k].width);
  }
  // One legend entry per series name (the same two in both panels), each
  // with its text and a swatch of its colour.
  ASSERT_EQ(layout.legend_text.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    expect_text(*image, layout.legend_text[i], "legend text");
    const PixelRect& s = layout.legend_swatch[i];
    ASSERT_TRUE(inside(*image, s));
    EXPECT_EQ(pixel(*image, s.x + s.width / 2, s.y + s.height / 2), series_colour(i));
  }
  // Text boxes do not overlap the title.
  EXPECT_LE(layout.title.y + layout.title.height, layout.panel_titles[0].y + layout.panel_titles[0].height);
}

TEST(Plot, BarChartDrawsTitleAxisBarLabelsAndLegend) {
  BarChart c;
  c.title = "bench nn (test)";
  c.axis = "time relative to the reference (ratio)";
  c.kind_names = {"ours", "theirs", "other"};
  c.groups.push_back(
      {"network", {{"ours int8", 0.8, "0.8 ms", BarKind::kOurs}, {"theirs int8", 1.0, "1.0 ms", BarKind::kTheirs}}});
  PlotLayout layout;
  Result<RgbImage> image = render(c, &layout);
  ASSERT_TRUE(image) << image.error().message;
  expect_text(*image, layout.title, "title");
  ASSERT_EQ(layout.x_labels.size(), 1u);
  expect_text(*image, layout.x_labels[0], "axis label");
  ASSERT_EQ(layout.y_labels.size(), 2u);
  for (const PixelRect& r : layout.y_labels) expect_text(*image, r, "bar label");
  ASSERT_EQ(layout.legend_text.size(), 2u);  // the kinds in use: ours and theirs
  for (const PixelRect& r : layout.legend_text) expect_text(*image, r, "legend text");
  EXPECT_NE(layout.legend_colour[0], layout.legend_colour[1]);
}

TEST(Plot, RefusesAFigureWithoutTitleLabelsOrNames) {
  LineFigure f = two_panel_figure();
  f.title.clear();
  EXPECT_EQ(render(f).error().code, ErrorCode::kInvalidArgument);
  f = two_panel_figure();
  f.panels[1].x.label.clear();
  EXPECT_FALSE(render(f));
  f = two_panel_figure();
  f.panels[0].y.label.clear();
  EXPECT_FALSE(render(f));
  f = two_panel_figure();
  f.panels[0].series[1].name.clear();
  EXPECT_FALSE(render(f));
  f = two_panel_figure();
  f.panels[0].x.max = f.panels[0].x.min;
  EXPECT_FALSE(render(f));
  BarChart empty;
  empty.title = "t";
  empty.axis = "a";
  empty.groups.push_back({"g", {}});
  EXPECT_EQ(render(empty).error().code, ErrorCode::kInvalidArgument);
  BarChart no_axis = empty;
  no_axis.groups[0].bars.push_back({"b", 1.0, "", BarKind::kOurs});
  no_axis.axis.clear();
  EXPECT_FALSE(render(no_axis));
}

ImageFigure small_image() {
  ImageFigure f;
  f.title = "Depth map (test)";
  f.image = {64, 48, std::vector<std::uint8_t>(64 * 48 * 3, 90)};
  f.x = {"x (mm)", -32.0, 32.0, 10.0};
  f.y = {"y (mm, down)", -24.0, 24.0, 10.0};
  f.legend = {{"no data", {0, 0, 0}}};
  f.colour_bar = ColourBar{"depth (mm)", -5.0, 5.0};
  return f;
}

TEST(Plot, ImageFigureFramesThePictureWithTitleAxesLegendAndColourBar) {
  PlotLayout layout;
  Result<RgbImage> image = render(small_image(), &layout);
  ASSERT_TRUE(image) << image.error().message;
  expect_text(*image, layout.title, "title");
  ASSERT_EQ(layout.x_labels.size(), 1u);
  ASSERT_EQ(layout.y_labels.size(), 1u);
  expect_text(*image, layout.x_labels[0], "x label");
  expect_text(*image, layout.y_labels[0], "y label");
  // The legend entry and the colour bar's label.
  ASSERT_EQ(layout.legend_text.size(), 2u);
  for (const PixelRect& r : layout.legend_text) expect_text(*image, r, "legend");
  // The colour bar runs from yellow (near) to dark purple (far).
  const PixelRect& bar = layout.legend_swatch.back();
  const Rgb near = pixel(*image, bar.x + 2, bar.y + bar.height / 2);
  const Rgb far = pixel(*image, bar.x + bar.width - 3, bar.y + bar.height / 2);
  EXPECT_GT(near[0] + near[1], far[0] + far[1]);
  // The picture itself is inside, at twice its size (small maps are enlarged).
  EXPECT_GE(image->width, 2 * 64);
  EXPECT_GE(image->height, 2 * 48);
}

TEST(Plot, RefusesAnImageWithoutTitleLegendOrMatchingPixels) {
  ImageFigure f = small_image();
  f.title.clear();
  EXPECT_FALSE(render(f));
  f = small_image();
  f.legend.clear();
  f.colour_bar.reset();
  EXPECT_FALSE(render(f));
  f = small_image();
  f.image.pixels.pop_back();
  EXPECT_EQ(render(f).error().code, ErrorCode::kInvalidArgument);
  f = small_image();
  f.y.label.clear();
  EXPECT_FALSE(render(f));
}

TEST(Plot, CdfSeriesStepsUpOneSampleAtATimeAndStaysBelowOneForMissingSamples) {
  // 3 of 4 samples answered, one of them past the edge: half within it.
  const Series s = cdf_series("m", series_colour(0), {2.0, 1.0, 7.0}, 4, 5.0);
  ASSERT_FALSE(s.points.empty());
  EXPECT_EQ(s.points.front(), std::make_pair(0.0, 0.0));
  EXPECT_EQ(s.points.back(), std::make_pair(5.0, 0.5));
  for (std::size_t i = 1; i < s.points.size(); ++i) {
    EXPECT_GE(s.points[i].first, s.points[i - 1].first);
    EXPECT_GE(s.points[i].second, s.points[i - 1].second);
    EXPECT_LE(s.points[i].first, 5.0);
  }
  // The first step is at the smallest value.
  EXPECT_EQ(s.points[1], std::make_pair(1.0, 0.0));
  EXPECT_EQ(s.points[2], std::make_pair(1.0, 0.25));
}

TEST(Plot, WritesAPngAndRefusesAnUnwritablePath) {
  const auto dir = testing::scratch_dir("eval");
  ASSERT_TRUE(write_png(dir / "f.png", two_panel_figure()));
  const std::vector<std::uint8_t> bytes = testing::read_bytes(dir / "f.png");
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_TRUE(std::equal(signature, signature + 8, bytes.begin()));
  EXPECT_FALSE(write_png(dir / "no" / "such" / "dir.png", two_panel_figure()));
}

}  // namespace
}  // namespace sparseface::eval
