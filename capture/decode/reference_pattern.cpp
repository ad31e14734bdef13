#include "capture/decode/reference_pattern.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include "capture/decode/dot_detector.h"

namespace sparseface {

Result<ReferencePattern> calibrate_reference(std::span<const IrFrame> plane_frames, const SensorConfig& config) {
  const auto invalid = [](std::string message) { return Error{ErrorCode::kInvalidArgument, std::move(message)}; };
  if (plane_frames.empty()) return invalid("calibrate_reference: no frames");
  const std::uint32_t width = config.camera.width, height = config.camera.height;
  if (width < 3 || height < 3 || width > kIrFrameMaxWidth || height > kIrFrameMaxHeight) {
    return invalid("calibrate_reference: camera size out of range");
  }
  const std::uint32_t bits = plane_frames.front().bits_per_pixel;
  for (std::size_t i = 0; i < plane_frames.size(); ++i) {
    const IrFrame& f = plane_frames[i];
    const IrFrameCheck c = check(f, /*scan_pixels=*/true);
    if (c != IrFrameCheck::kOk) {
      return invalid("calibrate_reference: frame " + std::to_string(i) + ": " + to_string(c));
    }
    if (f.width != width || f.height != height) {
      return invalid("calibrate_reference: frame " + std::to_string(i) + " is " + std::to_string(f.width) + "x" +
                     std::to_string(f.height) + ", the camera " + std::to_string(width) + "x" + std::to_string(height));
    }
    if (f.bits_per_pixel != bits) return invalid("calibrate_reference: frames differ in bit depth");
  }

  // Sum of the frames, or past 8 frames (the detector's background sums hold
  // 8 rows of values up to 8191) their mean scaled to that range.
  const std::size_t n_pixels = static_cast<std::size_t>(width) * height;
  const std::uint32_t max_dn = (1u << bits) - 1;
  const auto n = static_cast<std::uint32_t>(plane_frames.size());
  const std::uint32_t scale = std::max<std::uint32_t>(1, std::min<std::uint32_t>(n, 8191u / max_dn));
  std::vector<std::uint32_t> sum(n_pixels, 0);
  for (const IrFrame& f : plane_frames) {
    for (std::size_t i = 0; i < n_pixels; ++i) sum[i] += f.pixels[i];
  }
  std::vector<std::uint16_t> image(n_pixels);
  for (std::size_t i = 0; i < n_pixels; ++i) {
    image[i] = static_cast<std::uint16_t>((static_cast<std::uint64_t>(sum[i]) * scale + n / 2) / n);
  }

  // The averaged frames are cleaner than one: a stricter threshold keeps noise
  // peaks out of the reference (each would be a false candidate forever).
  DotDetectorOptions options;
  options.threshold_sigma = 6.0f;
  DotDetector detector(config, options);
  std::vector<DetectedDot> found(1u << 16);
  const std::size_t count = detector.detect_pixels(image.data(), width, height, bits, static_cast<double>(scale),
                                                   static_cast<double>(n), found);
  if (count < 16) {
    return Error{ErrorCode::kCorrupt,
                 "calibrate_reference: only " + std::to_string(count) + " dots found in the plane frames"};
  }
  ReferencePattern reference;
  reference.config = config;
  reference.dots.reserve(count);
  for (std::size_t i = 0; i < count; ++i) reference.dots.emplace_back(found[i].u, found[i].v);
  return reference;
}

}  // namespace sparseface
