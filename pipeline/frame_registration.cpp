#include "pipeline/frame_registration.h"

namespace sparseface {

FrameRegistration::FrameRegistration(DrnetRegistration drnet, FrameRegistrationOptions options)
    : drnet_(std::move(drnet)), options_(options) {}

Result<FrameRegistration> FrameRegistration::create(std::unique_ptr<InferenceNetwork> network,
                                                    FrameRegistrationOptions options) {
  auto drnet = DrnetRegistration::create(std::move(network), options.drnet);
  if (!drnet) return drnet.error();
  return FrameRegistration(std::move(drnet).value(), options);
}

Status FrameRegistration::set_reference(const SparseFrame& reference) {
  if (auto s = drnet_.set_target(reference); !s.ok()) return s;
  return target_.prepare(reference, /*with_normals=*/true);
}

Result<FrameRegistrationResult> FrameRegistration::register_frame(const SparseFrame& frame) {
  if (!target_.prepared()) return Error{ErrorCode::kInvalidArgument, "registration: set_reference first"};
  FrameRegistrationResult r;
  auto estimate = drnet_.register_source(frame);
  if (!estimate) return estimate.error();
  r.drnet = *estimate;
  r.transform = estimate->transform;
  const std::span<const Eigen::Vector3f> points = drnet_.source_points();
  if (options_.refine.enabled) {
    auto icp = aligner_.align(points, target_, estimator_, options_.refine.icp, r.transform);
    // ICP that finds nothing to hold on to keeps DRNet's answer; the quality
    // check below judges whichever transform is kept.
    if (icp) {
      r.icp = *icp;
      r.refined = true;
      r.transform = icp->transform;
    }
  }
  r.quality = assess_registration(target_, points, r.transform, options_.quality);
  return r;
}

}  // namespace sparseface
