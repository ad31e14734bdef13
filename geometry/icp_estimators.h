// ICP's transformation estimators (Open3D's TransformationEstimation): given
// the source points under the current estimate and their correspondences in
// the target, the rigid increment that best reduces the estimator's error.
// One interface, one class per error metric; new metrics add a class here
// and nothing else changes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>

#include "geometry/icp_target.h"
#include "geometry/rigid_transform.h"
#include "geometry/robust_kernel.h"

namespace sparseface {

struct IcpCorrespondence {
  std::uint32_t source = 0;  // index into the source points
  std::uint32_t target = 0;  // index into the target's points
  float distance_sq = 0.0f;  // mm^2, between the moved source point and the target point
};

class TransformationEstimator {
 public:
  virtual ~TransformationEstimator() = default;
  virtual const char* name() const = 0;
  virtual bool needs_target_normals() const = 0;
  // Fewest correspondences that determine the increment.
  virtual std::size_t min_correspondences() const = 0;
  // The increment T (applied after the current estimate: new = T * current),
  // or nothing when the correspondences do not determine one (too few,
  // degenerate geometry, every weight zero). Allocates nothing.
  virtual std::optional<RigidTransform> estimate(std::span<const Eigen::Vector3d> moved_source, const IcpTarget& target,
                                                 std::span<const IcpCorrespondence> correspondences,
                                                 const RobustKernel& kernel) const = 0;
};

// Minimises sum w ||T p - q||^2 in closed form (weighted Kabsch/Umeyama
// without scale: SVD of the weighted cross-covariance).
class PointToPointEstimator final : public TransformationEstimator {
 public:
  const char* name() const override { return "point-to-point"; }
  bool needs_target_normals() const override { return false; }
  std::size_t min_correspondences() const override { return 3; }
  std::optional<RigidTransform> estimate(std::span<const Eigen::Vector3d> moved_source, const IcpTarget& target,
                                         std::span<const IcpCorrespondence> correspondences,
                                         const RobustKernel& kernel) const override;
};

// Minimises sum w ((T p - q) . n_q)^2 by one Gauss-Newton step of the
// small-angle linearisation (the 6x6 normal equations), about the
// correspondences' target centroid for conditioning; the rotation is then
// rebuilt exactly from the solved rotation vector, so it stays orthonormal.
class PointToPlaneEstimator final : public TransformationEstimator {
 public:
  const char* name() const override { return "point-to-plane"; }
  bool needs_target_normals() const override { return true; }
  std::size_t min_correspondences() const override { return 6; }
  std::optional<RigidTransform> estimate(std::span<const Eigen::Vector3d> moved_source, const IcpTarget& target,
                                         std::span<const IcpCorrespondence> correspondences,
                                         const RobustKernel& kernel) const override;
};

}  // namespace sparseface
