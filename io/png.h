// PNG images through libpng: 8-bit grey, 16-bit grey (depth in mm, say),
// 8-bit RGB. Pixels are row-major, top row first, width * height (* 3 for
// RGB) values; a size that does not match is kInvalidArgument.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

#include "common/result.h"
// The image-making helpers (colorize_depth, colorize_coordinates) that
// produce what write_png_rgb8 takes.
#include "io/colorize.h"

namespace sparseface {

Status write_png_gray8(const std::filesystem::path& path, int width, int height, std::span<const std::uint8_t> pixels);
Status write_png_gray16(const std::filesystem::path& path, int width, int height,
                        std::span<const std::uint16_t> pixels);
Status write_png_rgb8(const std::filesystem::path& path, int width, int height, std::span<const std::uint8_t> rgb);

}  // namespace sparseface
