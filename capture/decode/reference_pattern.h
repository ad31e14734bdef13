// The decoder's calibration: where each projector dot appears in the image of
// a frontal plane at config.reference_distance_mm.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "frames/ir_frame.h"
#include "capture/sensor_config.h"
#include "common/result.h"

namespace sparseface {

struct ReferencePattern {
  SensorConfig config;
  std::vector<Eigen::Vector2f> dots;  // (u, v) in the reference image
};

// Detects the dots in one or more frames of the frontal plane at
// config.reference_distance_mm, averaging the frames first to beat the noise
// (a sum of up to 8 frames at 10 bits, a scaled mean past that). Errors:
// no frames, a frame that fails check(), frames whose size differs from the
// config's camera or from each other, or too few dots found.
Result<ReferencePattern> calibrate_reference(std::span<const IrFrame> plane_frames, const SensorConfig& config);

}  // namespace sparseface
