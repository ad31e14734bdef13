// Whether a registration can be trusted: the moved source must lie on the
// target's surface over a large enough share of its points. Used to reject
// an unlock attempt (or drop one frame of a burst) rather than fuse a frame
// that was registered wrongly.
//
// For each moved source point: its nearest target point q (KD-tree) within
// neighbour_distance_mm, and the point-to-plane distance |n_q . (p - q)| to
// the target surface there. The score is the share of source points within
// surface_distance_mm of the surface: about the share of the two views that
// overlap when the registration is right (sensor noise moves a tenth of the
// points by sigma 2 mm), and it falls quickly with a few degrees of error,
// because a turned face leaves the target's surface everywhere but near the
// axis. The residual RMS of those inliers is reported beside it.
//
// Thresholds: min_score is chosen on validation seeds (the model card says
// how); the score is a fraction, comparable across frames and sets.
#pragma once

#include <Eigen/Core>
#include <span>

#include "geometry/icp_target.h"
#include "geometry/rigid_transform.h"

namespace sparseface {

struct QualityOptions {
  float neighbour_distance_mm = 6.0f;  // about 1.5 sample spacings
  float surface_distance_mm = 1.5f;
  double min_score = 0.55;  // trusted at or above (validation seeds, see the model card)
};

struct RegistrationQuality {
  double score = 0.0;          // share of source points on the target surface
  double inlier_rms_mm = 0.0;  // point-to-plane RMS over those points
  std::uint32_t inliers = 0;
  bool trusted = false;
};

// `target` must be prepared with normals. Allocates nothing.
RegistrationQuality assess_registration(const IcpTarget& target, std::span<const Eigen::Vector3f> source,
                                        const RigidTransform& source_to_target, const QualityOptions& options = {});

}  // namespace sparseface
