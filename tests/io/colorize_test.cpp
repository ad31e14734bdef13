#include "io/colorize.h"

#include <gtest/gtest.h>

#include <limits>

#include "io/colormap.h"

namespace sparseface {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

Rgb pixel(const std::vector<std::uint8_t>& rgb, std::size_t i) { return {rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]}; }

int luminance(const Rgb& c) { return 2 * c[0] + 7 * c[1] + c[2]; }

TEST(Viridis, EndsAndMonotoneLightness) {
  EXPECT_EQ(viridis(0.0f), (Rgb{0x44, 0x01, 0x54}));
  EXPECT_EQ(viridis(1.0f), (Rgb{0xfd, 0xe7, 0x25}));
  EXPECT_EQ(viridis(-3.0f), viridis(0.0f));
  EXPECT_EQ(viridis(7.0f), viridis(1.0f));
  EXPECT_EQ(viridis(std::numeric_limits<float>::quiet_NaN()), viridis(0.0f));
  // Perceptual maps get lighter all the way: that is what lets depth read
  // correctly in greyscale.
  int previous = -1;
  for (int i = 0; i <= 100; ++i) {
    const int l = luminance(viridis(static_cast<float>(i) / 100.0f));
    EXPECT_GT(l, previous) << "t = " << i / 100.0;
    previous = l;
  }
}

TEST(ColorizeDepth, NearIsWarmFarIsDarkMaskedIsBlack) {
  const std::vector<float> depth = {300.0f, 350.0f, 400.0f, 10.0f, std::numeric_limits<float>::quiet_NaN(), 325.0f};
  const std::vector<std::uint8_t> mask = {1, 1, 1, 0, 1, 1};
  const std::vector<std::uint8_t> rgb = colorize_depth(depth, mask, 3, 2);
  ASSERT_EQ(rgb.size(), 18u);
  EXPECT_EQ(pixel(rgb, 0), viridis(1.0f));  // nearest valid: warm end
  EXPECT_EQ(pixel(rgb, 1), viridis(0.5f));
  EXPECT_EQ(pixel(rgb, 2), viridis(0.0f));   // farthest valid: dark end
  EXPECT_EQ(pixel(rgb, 3), (Rgb{0, 0, 0}));  // masked out, and its depth ignored for the range
  EXPECT_EQ(pixel(rgb, 4), (Rgb{0, 0, 0}));  // non-finite
  EXPECT_EQ(pixel(rgb, 5), viridis(0.75f));
}

TEST(ColorizeDepth, FlatAndEmptyAndMismatched) {
  const std::vector<float> flat = {5.0f, 5.0f};
  const std::vector<std::uint8_t> both = {1, 1};
  const std::vector<std::uint8_t> none = {0, 0};
  EXPECT_EQ(pixel(colorize_depth(flat, both, 2, 1), 1), viridis(1.0f));
  EXPECT_EQ(colorize_depth(flat, none, 2, 1), std::vector<std::uint8_t>(6, 0));
  EXPECT_TRUE(colorize_depth(flat, both, 3, 1).empty());
  EXPECT_TRUE(colorize_depth(flat, std::vector<std::uint8_t>{1}, 2, 1).empty());
}

TEST(ColorizeCoordinates, EachChannelSpansItsOwnRange) {
  const std::vector<float> x = {-10.0f, 0.0f, 10.0f, 999.0f};
  const std::vector<float> y = {5.0f, 6.0f, 7.0f, -999.0f};
  const std::vector<float> z = {300.0f, 400.0f, 350.0f, 0.0f};
  const std::vector<std::uint8_t> mask = {1, 1, 1, 0};
  const std::vector<std::uint8_t> rgb = colorize_coordinates(x, y, z, mask, 2, 2);
  ASSERT_EQ(rgb.size(), 12u);
  EXPECT_EQ(pixel(rgb, 0), (Rgb{0, 0, 0}));
  EXPECT_EQ(pixel(rgb, 1), (Rgb{128, 128, 255}));
  EXPECT_EQ(pixel(rgb, 2), (Rgb{255, 255, 128}));
  EXPECT_EQ(pixel(rgb, 3), (Rgb{0, 0, 0}));
  EXPECT_TRUE(colorize_coordinates(x, y, z, mask, 3, 1).empty());
}

}  // namespace
}  // namespace sparseface
