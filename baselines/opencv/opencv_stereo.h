// OpenCV's block matchers on the IR image against the calibration reference
// image: the outside baseline the speckle decoder is compared with.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "frames/ir_frame.h"
#include "capture/sensor_config.h"

namespace sparseface::eval {

enum class StereoMatcher { kSgbm, kBm };
const char* to_string(StereoMatcher m);

class OpenCvStereo {
 public:
  // `reference` is the image of the calibration plane (the "right" image).
  OpenCvStereo(StereoMatcher matcher, const SensorConfig& config, const IrFrame& reference);
  ~OpenCvStereo();
  OpenCvStereo(const OpenCvStereo&) = delete;
  OpenCvStereo& operator=(const OpenCvStereo&) = delete;

  // Disparity u - u_ref per pixel (row-major, width x height); NaN where the
  // matcher found none.
  void compute(const IrFrame& frame, std::vector<float>& disparity);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sparseface::eval
