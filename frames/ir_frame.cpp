#include "frames/ir_frame.h"

namespace sparseface {

const char* to_string(IrFrameCheck check) {
  switch (check) {
    case IrFrameCheck::kOk: return "ok";
    case IrFrameCheck::kBadVersion: return "unsupported IR frame version";
    case IrFrameCheck::kBadSize: return "width or height out of range";
    case IrFrameCheck::kBadBitDepth: return "bits per pixel must be 8 or 10";
    case IrFrameCheck::kNotValid: return "frame not marked valid by its source";
    case IrFrameCheck::kPixelOverflow: return "pixel value exceeds the bit depth";
  }
  return "unknown";
}

IrFrameCheck check(const IrFrame& frame, bool scan_pixels) {
  if (frame.version != kIrFrameVersion) return IrFrameCheck::kBadVersion;
  if (const IrFrameCheck header = check_ir_header(frame.width, frame.height, frame.bits_per_pixel);
      header != IrFrameCheck::kOk) {
    return header;
  }
  if (frame.valid != 1) return IrFrameCheck::kNotValid;
  if (scan_pixels) {
    const std::uint16_t limit = static_cast<std::uint16_t>((1u << frame.bits_per_pixel) - 1);
    const std::size_t n = static_cast<std::size_t>(frame.width) * frame.height;
    std::uint16_t max = 0;
    for (std::size_t i = 0; i < n; ++i) max = frame.pixels[i] > max ? frame.pixels[i] : max;
    if (max > limit) return IrFrameCheck::kPixelOverflow;
  }
  return IrFrameCheck::kOk;
}

}  // namespace sparseface
