#include "baselines/opencv/opencv_stereo.h"

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace sparseface::eval {
namespace {

cv::Mat to_8bit(const IrFrame& f) {
  cv::Mat out(static_cast<int>(f.height), static_cast<int>(f.width), CV_8UC1);
  const int shift = f.bits_per_pixel == 10 ? 2 : 0;
  for (std::uint32_t y = 0; y < f.height; ++y) {
    auto* row = out.ptr<std::uint8_t>(static_cast<int>(y));
    for (std::uint32_t x = 0; x < f.width; ++x) row[x] = static_cast<std::uint8_t>(f.at(x, y) >> shift);
  }
  return out;
}

}  // namespace

const char* to_string(StereoMatcher m) { return m == StereoMatcher::kSgbm ? "opencv_sgbm" : "opencv_bm"; }

struct OpenCvStereo::Impl {
  cv::Ptr<cv::StereoMatcher> matcher;
  cv::Mat reference;
  cv::Mat disparity16;
};

OpenCvStereo::OpenCvStereo(StereoMatcher kind, const SensorConfig& config, const IrFrame& reference)
    : impl_(std::make_unique<Impl>()) {
  // The disparity range of the decoding depth range, widened to OpenCV's
  // multiple of 16.
  const double fb = config.camera.focal_px * config.projector.baseline_mm;
  const double z0 = config.reference_distance_mm;
  const int min_d = static_cast<int>(std::floor(fb * (1.0 / config.max_depth_mm - 1.0 / z0))) - 1;
  const int max_d = static_cast<int>(std::ceil(fb * (1.0 / config.min_depth_mm - 1.0 / z0))) + 1;
  const int num = ((max_d - min_d + 15) / 16) * 16;
  if (kind == StereoMatcher::kSgbm) {
    // Block size 5 covers a dot and its surroundings; P1/P2 the usual 8/32 * channels * block^2.
    constexpr int kBlock = 5;
    impl_->matcher = cv::StereoSGBM::create(min_d, num, kBlock, 8 * kBlock * kBlock, 32 * kBlock * kBlock, 1, 0, 5, 100,
                                            1, cv::StereoSGBM::MODE_SGBM);
  } else {
    auto bm = cv::StereoBM::create(num, 9);
    bm->setMinDisparity(min_d);
    bm->setTextureThreshold(0);
    bm->setUniquenessRatio(5);
    impl_->matcher = bm;
  }
  impl_->reference = to_8bit(reference);
}

OpenCvStereo::~OpenCvStereo() = default;

void OpenCvStereo::compute(const IrFrame& frame, std::vector<float>& disparity) {
  const cv::Mat left = to_8bit(frame);
  impl_->matcher->compute(left, impl_->reference, impl_->disparity16);
  const int min_d = impl_->matcher->getMinDisparity();
  disparity.assign(static_cast<std::size_t>(frame.width) * frame.height, std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < impl_->disparity16.rows; ++y) {
    const auto* row = impl_->disparity16.ptr<std::int16_t>(y);
    for (int x = 0; x < impl_->disparity16.cols; ++x) {
      // Invalid pixels hold (min_d - 1) * 16.
      if (row[x] < min_d * 16) continue;
      disparity[static_cast<std::size_t>(y) * frame.width + static_cast<std::size_t>(x)] = row[x] / 16.0f;
    }
  }
}

}  // namespace sparseface::eval
