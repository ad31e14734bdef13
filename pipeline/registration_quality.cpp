#include "pipeline/registration_quality.h"

#include <cmath>

namespace sparseface {

RegistrationQuality assess_registration(const IcpTarget& target, std::span<const Eigen::Vector3f> source,
                                        const RigidTransform& source_to_target, const QualityOptions& options) {
  RegistrationQuality q;
  if (!target.has_normals() || source.empty()) return q;
  const Eigen::Matrix3f r = source_to_target.rotation.matrix().cast<float>();
  const Eigen::Vector3f t = source_to_target.translation.cast<float>();
  const float max_sq = options.neighbour_distance_mm * options.neighbour_distance_mm;
  double sum_sq = 0.0;
  for (const Eigen::Vector3f& s : source) {
    const Eigen::Vector3f p = r * s + t;
    const auto nearest = target.tree().nearest(p);
    if (!nearest || nearest->distance_sq > max_sq) continue;
    const float d = std::abs(target.normals()[nearest->index].dot(p - target.points()[nearest->index]));
    if (d <= options.surface_distance_mm) {
      ++q.inliers;
      sum_sq += static_cast<double>(d) * static_cast<double>(d);
    }
  }
  q.score = static_cast<double>(q.inliers) / static_cast<double>(source.size());
  q.inlier_rms_mm = q.inliers > 0 ? std::sqrt(sum_sq / q.inliers) : 0.0;
  q.trusted = q.score >= options.min_score;
  return q;
}

}  // namespace sparseface
