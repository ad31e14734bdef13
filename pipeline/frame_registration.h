// Registration of one frame to the burst's reference, as the pipeline runs
// it (DESIGN.md: coordinate maps -> DRNet twice -> optional ICP refinement
// -> pose per frame), with the quality check on the result.
//
// The reference is prepared once per burst (set_reference): DRNet's target
// map and centroid, and the ICP target (KD-tree and normals), which the
// quality check uses too. Each later frame then costs two network passes,
// a few ICP iterations and one quality pass.
#pragma once

#include <memory>
#include <vector>

#include "common/result.h"
#include "geometry/icp.h"
#include "pipeline/drnet_registration.h"
#include "pipeline/registration_quality.h"

namespace sparseface {

struct RefineOptions {
  bool enabled = true;
  // A few point-to-plane iterations from DRNet's two passes. A short reach
  // keeps only correspondences on the same patch of skin (2.5 mm leaves a
  // margin for a worse first estimate); more iterations change nothing; the
  // image-cell grid finds the correspondences (the start is close) for less
  // than the KD-tree, with the same errors. How reach, iterations and search
  // were chosen: models/drnet/README.md, "Refinement after DRNet".
  IcpOptions icp = [] {
    IcpOptions o;
    o.criteria.max_correspondence_distance_mm = 2.5f;
    o.criteria.max_iterations = 4;
    o.search = CorrespondenceSearch::kProjectiveGrid;
    o.criteria.relative_fitness = 1e-4;
    o.criteria.relative_rmse = 1e-4;
    o.kernel = RobustKernel::tukey(6.0);
    return o;
  }();
};

struct FrameRegistrationOptions {
  DrnetOptions drnet{};
  RefineOptions refine{};
  QualityOptions quality{};
};

struct FrameRegistrationResult {
  RigidTransform transform;  // frame point -> reference point, camera coordinates
  DrnetEstimate drnet;
  IcpResult icp;  // when refined
  bool refined = false;
  RegistrationQuality quality;
};

class FrameRegistration {
 public:
  static Result<FrameRegistration> create(std::unique_ptr<InferenceNetwork> network,
                                          FrameRegistrationOptions options = {});

  Status set_reference(const SparseFrame& reference);
  Result<FrameRegistrationResult> register_frame(const SparseFrame& frame);

  const FrameRegistrationOptions& options() const { return options_; }
  const IcpTarget& reference_target() const { return target_; }

 private:
  FrameRegistration(DrnetRegistration drnet, FrameRegistrationOptions options);

  DrnetRegistration drnet_;
  FrameRegistrationOptions options_;
  IcpTarget target_;
  IcpAligner aligner_;
  PointToPlaneEstimator estimator_;
};

}  // namespace sparseface
