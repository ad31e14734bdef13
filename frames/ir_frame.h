// IrFrame: one raw mono image from the IR camera of the depth module, the
// type the capture stage hands to the speckle decoder. It follows the design
// card's rule for types that cross a boundary: fixed capacity, trivially
// copyable, versioned, a sequence number and a steady-clock timestamp.
// Instead of a checksum over 600 kB of pixels on the hot path it carries a
// validity flag set by the source; files of frames (recordings) are
// checksummed per frame by io/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace sparseface {

inline constexpr std::uint32_t kIrFrameVersion = 1;
inline constexpr std::uint32_t kIrFrameMaxWidth = 1280;
inline constexpr std::uint32_t kIrFrameMaxHeight = 800;

enum class IrFrameCheck : std::uint8_t { kOk = 0, kBadVersion, kBadSize, kBadBitDepth, kNotValid, kPixelOverflow };
const char* to_string(IrFrameCheck check);

struct IrFrame {
  std::uint32_t version = kIrFrameVersion;
  std::uint32_t width = 0;            // pixels, <= kIrFrameMaxWidth
  std::uint32_t height = 0;           // pixels, <= kIrFrameMaxHeight
  std::uint32_t bits_per_pixel = 10;  // 8 or 10: pixel values are < 2^bits
  std::uint64_t sequence_number = 0;
  std::int64_t capture_time_ns = 0;  // steady clock
  std::uint32_t sensor_id = 0;
  std::uint32_t valid = 0;  // 1 once the source filled the frame completely
  // Row-major, width * height used, row stride = width.
  std::uint16_t pixels[kIrFrameMaxWidth * kIrFrameMaxHeight];

  std::uint16_t at(std::uint32_t x, std::uint32_t y) const { return pixels[y * width + x]; }
};
static_assert(std::is_trivially_copyable_v<IrFrame>);
static_assert(std::is_standard_layout_v<IrFrame>);

// The rule for a frame's size and bit depth, in one place for check() and
// the recording codec (io/record_codec.cpp), which reads headers before it
// has a frame.
inline IrFrameCheck check_ir_header(std::uint32_t width, std::uint32_t height, std::uint32_t bits) {
  if (width == 0 || height == 0 || width > kIrFrameMaxWidth || height > kIrFrameMaxHeight) {
    return IrFrameCheck::kBadSize;
  }
  if (bits != 8 && bits != 10) return IrFrameCheck::kBadBitDepth;
  return IrFrameCheck::kOk;
}

// Writes a fresh header (current version, size, bit depth; counters 0) and
// marks the frame not valid until its source has filled the pixels.
inline void set_ir_frame_header(IrFrame& frame, std::uint32_t width, std::uint32_t height, std::uint32_t bits) {
  frame.version = kIrFrameVersion;
  frame.width = width;
  frame.height = height;
  frame.bits_per_pixel = bits;
  frame.sequence_number = 0;
  frame.capture_time_ns = 0;
  frame.sensor_id = 0;
  frame.valid = 0;
}

// Checks the header (and, when `scan_pixels`, that no pixel exceeds the bit
// depth); never trusts the input.
IrFrameCheck check(const IrFrame& frame, bool scan_pixels = false);

}  // namespace sparseface
