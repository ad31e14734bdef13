// The bar chart PNG: a valid file of the documented width whose height grows
// with the bars, and clear errors for what cannot be drawn or written. (Its
// pixels are OpenCV's drawing; what the chart says is checked where it is
// built, bench nn's CLI test.)
#include "apps/bar_chart.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "common/file_bytes.h"
#include "common/scratch_dir.h"

namespace sparseface::apps {
namespace {

// IHDR's width and height (big-endian, after the 8-byte signature and the chunk's length and type).
std::pair<std::uint32_t, std::uint32_t> png_size(const std::vector<std::uint8_t>& b) {
  auto be32 = [&](std::size_t i) {
    return std::uint32_t{b[i]} << 24 | std::uint32_t{b[i + 1]} << 16 | std::uint32_t{b[i + 2]} << 8 | b[i + 3];
  };
  return {be32(16), be32(20)};
}

BarChart chart_of(std::size_t groups, std::size_t bars) {
  BarChart c;
  c.title = "test";
  c.axis = "ratio";
  for (std::size_t g = 0; g < groups; ++g) {
    BarGroup group{"group " + std::to_string(g), {}};
    for (std::size_t i = 0; i < bars; ++i)
      group.bars.push_back({"bar", 0.4 * double(i), "text", i % 2 ? BarKind::kOurs : BarKind::kTheirs});
    c.groups.push_back(group);
  }
  return c;
}

TEST(BarChart, WritesAPngThatGrowsWithTheBars) {
  const auto dir = testing::scratch_dir("apps");
  ASSERT_TRUE(write_bar_chart_png(dir / "small.png", chart_of(1, 3)));
  ASSERT_TRUE(write_bar_chart_png(dir / "large.png", chart_of(3, 8)));  // bars beyond axis_max clip
  const std::vector<std::uint8_t> small = testing::read_bytes(dir / "small.png"),
                                  large = testing::read_bytes(dir / "large.png");
  ASSERT_GT(small.size(), 33u);
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_TRUE(std::equal(signature, signature + 8, small.begin()));
  EXPECT_EQ(png_size(small).first, 1100u);
  EXPECT_EQ(png_size(large).first, 1100u);
  EXPECT_GT(png_size(large).second, png_size(small).second);
}

TEST(BarChart, RefusesAnEmptyChartABadAxisAndAnUnwritablePath) {
  const auto dir = testing::scratch_dir("apps");
  const Status empty = write_bar_chart_png(dir / "e.png", chart_of(2, 0));
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  BarChart zero = chart_of(1, 2);
  zero.axis_max = 0.0;
  EXPECT_FALSE(write_bar_chart_png(dir / "z.png", zero));
  EXPECT_FALSE(write_bar_chart_png(dir / "no" / "such" / "dir.png", chart_of(1, 2)));
  EXPECT_FALSE(std::filesystem::exists(dir / "e.png"));
}

}  // namespace
}  // namespace sparseface::apps
