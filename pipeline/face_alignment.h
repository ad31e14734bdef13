// Alignment of a face cloud to the canonical face (the model's mean face at
// the protocol's standard pose, a template of a few thousand points), so
// that recognition sees every face in one pose: a probe turned 30 degrees
// and its frontal gallery scan then render to depth maps that differ only by
// shape, expression and what is hidden.
//
// Two point-to-plane ICP stages from the centroid guess: a wide reach that
// pulls any pose of the protocol's ranges in, then a short, trimmed one that
// ignores what is not face (a hand, a scarf) and the parts an expression
// moves most. The template is prepared once (KD-tree and normals); align()
// allocates nothing.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "common/result.h"
#include "geometry/icp.h"
#include "geometry/icp_estimators.h"
#include "geometry/icp_target.h"
#include "geometry/rigid_transform.h"

namespace sparseface {

// One alignment stage: ICP out to reach_mm, the trim_share of worst
// correspondences left out, stopping when neither fitness nor RMSE moves.
inline IcpOptions face_alignment_stage(float reach_mm, std::uint32_t iterations, double trim_share) {
  IcpOptions o;
  o.criteria.max_correspondence_distance_mm = reach_mm;
  o.criteria.max_iterations = iterations;
  o.criteria.relative_fitness = 1e-5;
  o.criteria.relative_rmse = 1e-5;
  o.trim_share = trim_share;
  return o;
}

struct FaceAlignmentOptions {
  IcpOptions coarse = face_alignment_stage(20.0f, 30, 0.1);
  IcpOptions fine = [] {
    IcpOptions o = face_alignment_stage(6.0f, 20, 0.25);
    o.kernel = RobustKernel::tukey(4.0);
    return o;
  }();
  // A cloud with more points is thinned by a regular stride to this many for
  // the fine stage, and to coarse_points for the coarse one. Fewer coarse
  // points cost less, but the fine stage then ends a little elsewhere on some
  // faces (models/frnet/README.md, "Alignment cost"): the shipped FRNet was
  // trained on maps made with these defaults, so change them with a retrain.
  std::size_t max_points = 3000;
  std::size_t coarse_points = 3000;
  // Below this share of points within the fine reach the face is rejected.
  double min_fitness = 0.5;
};

struct FaceAlignment {
  RigidTransform to_canonical;  // cloud point -> canonical face point
  IcpResult coarse;
  IcpResult fine;
  bool accepted = false;  // fine.fitness >= min_fitness
};

class FaceAligner {
 public:
  // `canonical_face`: the template's points (3 to kSparseFrameCapacity).
  static Result<FaceAligner> create(std::span<const Eigen::Vector3f> canonical_face, FaceAlignmentOptions options = {});

  // Errors: an empty or non-finite cloud, no correspondence at the start.
  // A poor fit is a result (accepted = false), not an error.
  Result<FaceAlignment> align(std::span<const Eigen::Vector3f> cloud);

  const IcpTarget& canonical_face() const { return target_; }
  const FaceAlignmentOptions& options() const { return options_; }

 private:
  explicit FaceAligner(FaceAlignmentOptions options);
  static std::span<const Eigen::Vector3f> thin(std::span<const Eigen::Vector3f> cloud, std::size_t n,
                                               std::vector<Eigen::Vector3f>& buffer);

  FaceAlignmentOptions options_;
  IcpTarget target_;
  IcpAligner aligner_;
  PointToPlaneEstimator estimator_;
  std::vector<Eigen::Vector3f> thinned_, coarse_;
};

}  // namespace sparseface
