// Images for looking at maps: planar float arrays (row-major, width *
// height) plus a mask (non-zero = valid) in, packed RGB8 out, ready for
// write_png_rgb8. Independent of any map type so that any producer of
// coordinate or depth maps can use them.
//
// Each returns an empty vector when an input's size is not width * height
// (or width, height are not positive): a caller's bug, and an empty image
// fails loudly in write_png_rgb8.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace sparseface {

// Viridis over the masked depth range, near = warm (yellow), far = dark
// purple; masked-out and non-finite pixels black. A flat range (one depth
// value) shows every valid pixel as near.
std::vector<std::uint8_t> colorize_depth(std::span<const float> depth, std::span<const std::uint8_t> mask, int width,
                                         int height);

// x, y, z each stretched over its own masked range to R, G, B (min -> 0,
// max -> 255; a flat channel is 128); masked-out pixels, and pixels with
// any non-finite coordinate, black.
std::vector<std::uint8_t> colorize_coordinates(std::span<const float> x, std::span<const float> y,
                                               std::span<const float> z, std::span<const std::uint8_t> mask, int width,
                                               int height);

}  // namespace sparseface
