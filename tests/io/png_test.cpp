// PNG files are read back with libpng itself: what we wrote is what any
// PNG reader sees.
#include "io/png.h"

#include <gtest/gtest.h>
#include <png.h>

#include <csetjmp>
#include <cstdio>

#include "io_test_support.h"

namespace sparseface {
namespace {

using test::scratch_dir;

struct Decoded {
  bool ok = false;
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  std::vector<std::uint8_t> bytes;  // rows as stored (16-bit big-endian)
};

// setjmp lives here with only trivially destructible locals between it and
// libpng, so a libpng error jumps back safely.
bool decode_into(std::FILE* file, png_structp png, png_infop info, Decoded& out) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_read_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  out.width = png_get_image_width(png, info);
  out.height = png_get_image_height(png, info);
  out.bit_depth = png_get_bit_depth(png, info);
  out.color_type = png_get_color_type(png, info);
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  png_bytepp rows = png_get_rows(png, info);
  out.bytes.resize(row_bytes * out.height);
  for (std::uint32_t r = 0; r < out.height; ++r) std::memcpy(out.bytes.data() + r * row_bytes, rows[r], row_bytes);
  return true;
}

Decoded decode(const std::filesystem::path& path) {
  Decoded out;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return out;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  out.ok = decode_into(file, png, info, out);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  return out;
}

TEST(Png, Gray8ReadsBackTheSamePixels) {
  const auto path = scratch_dir() / "gray8.png";
  const int w = 7, h = 5;
  std::vector<std::uint8_t> pixels(w * h);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(i * 37 + 11);
  const Status s = write_png_gray8(path, w, h, pixels);
  ASSERT_TRUE(s) << s.error().message;

  const Decoded d = decode(path);
  ASSERT_TRUE(d.ok);
  EXPECT_EQ(d.width, 7u);
  EXPECT_EQ(d.height, 5u);
  EXPECT_EQ(d.bit_depth, 8);
  EXPECT_EQ(d.color_type, PNG_COLOR_TYPE_GRAY);
  EXPECT_EQ(d.bytes, pixels);
}

TEST(Png, Gray16ReadsBackTheSamePixels) {
  const auto path = scratch_dir() / "gray16.png";
  const int w = 4, h = 3;
  const std::vector<std::uint16_t> pixels = {0, 1, 255, 256, 300, 1000, 4095, 0x1234, 0x8000, 0xABCD, 0xFFFE, 0xFFFF};
  ASSERT_TRUE(write_png_gray16(path, w, h, pixels));

  const Decoded d = decode(path);
  ASSERT_TRUE(d.ok);
  EXPECT_EQ(d.bit_depth, 16);
  EXPECT_EQ(d.color_type, PNG_COLOR_TYPE_GRAY);
  ASSERT_EQ(d.bytes.size(), pixels.size() * 2);
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    EXPECT_EQ((d.bytes[2 * i] << 8) | d.bytes[2 * i + 1], pixels[i]) << "pixel " << i;
  }
}

TEST(Png, Rgb8ReadsBackTheSamePixels) {
  const auto path = scratch_dir() / "rgb.png";
  const int w = 3, h = 2;
  std::vector<std::uint8_t> rgb(w * h * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(255 - i * 13);
  ASSERT_TRUE(write_png_rgb8(path, w, h, rgb));

  const Decoded d = decode(path);
  ASSERT_TRUE(d.ok);
  EXPECT_EQ(d.width, 3u);
  EXPECT_EQ(d.height, 2u);
  EXPECT_EQ(d.bit_depth, 8);
  EXPECT_EQ(d.color_type, PNG_COLOR_TYPE_RGB);
  EXPECT_EQ(d.bytes, rgb);
}

TEST(Png, WrongSizesAreRefused) {
  const auto dir = scratch_dir();
  const std::vector<std::uint8_t> six(6);
  Status s = write_png_gray8(dir / "a.png", 2, 2, six);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("a.png"), std::string::npos);
  EXPECT_FALSE(write_png_rgb8(dir / "b.png", 2, 2, six));
  EXPECT_FALSE(write_png_gray8(dir / "c.png", 0, 6, six));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.png"));
}

TEST(Png, UnwritablePathIsIoError) {
  const std::vector<std::uint8_t> one(1);
  const Status s = write_png_gray8(scratch_dir() / "missing" / "x.png", 1, 1, one);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
}

TEST(Png, ColorizedDepthWritesAsRgb) {
  const auto path = scratch_dir() / "depth.png";
  const int w = 16, h = 8;
  std::vector<float> depth(w * h);
  std::vector<std::uint8_t> mask(w * h, 1);
  for (int i = 0; i < w * h; ++i) depth[i] = 280.0f + static_cast<float>(i % w);
  const std::vector<std::uint8_t> rgb = colorize_depth(depth, mask, w, h);
  ASSERT_TRUE(write_png_rgb8(path, w, h, rgb));
  const Decoded d = decode(path);
  ASSERT_TRUE(d.ok);
  EXPECT_EQ(d.bytes, rgb);
}

}  // namespace
}  // namespace sparseface
