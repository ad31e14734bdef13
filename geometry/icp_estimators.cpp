#include "geometry/icp_estimators.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace sparseface {
namespace {

Eigen::Vector3d target_point(const IcpTarget& target, const IcpCorrespondence& c) {
  return target.points()[c.target].cast<double>();
}

}  // namespace

const char* to_string(RobustKernelKind kind) {
  switch (kind) {
    case RobustKernelKind::kNone: return "none";
    case RobustKernelKind::kHuber: return "huber";
    case RobustKernelKind::kTukey: return "tukey";
  }
  return "?";
}

std::optional<RigidTransform> PointToPointEstimator::estimate(std::span<const Eigen::Vector3d> moved_source,
                                                              const IcpTarget& target,
                                                              std::span<const IcpCorrespondence> correspondences,
                                                              const RobustKernel& kernel) const {
  if (correspondences.size() < min_correspondences()) return std::nullopt;
  double weight_sum = 0.0;
  Eigen::Vector3d source_mean = Eigen::Vector3d::Zero(), target_mean = Eigen::Vector3d::Zero();
  for (const IcpCorrespondence& c : correspondences) {
    const Eigen::Vector3d& p = moved_source[c.source];
    const Eigen::Vector3d q = target_point(target, c);
    const double w = kernel.weight((p - q).norm());
    weight_sum += w;
    source_mean += w * p;
    target_mean += w * q;
  }
  if (!(weight_sum > 0.0)) return std::nullopt;
  source_mean /= weight_sum;
  target_mean /= weight_sum;
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  for (const IcpCorrespondence& c : correspondences) {
    const Eigen::Vector3d& p = moved_source[c.source];
    const Eigen::Vector3d q = target_point(target, c);
    const double w = kernel.weight((p - q).norm());
    cross.noalias() += w * (p - source_mean) * (q - target_mean).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // A reflection is not a rotation: flip the weakest axis when det < 0.
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  const Quaternion q = Quaternion::from_matrix(r);
  return RigidTransform{q, target_mean - q.matrix() * source_mean};
}

std::optional<RigidTransform> PointToPlaneEstimator::estimate(std::span<const Eigen::Vector3d> moved_source,
                                                              const IcpTarget& target,
                                                              std::span<const IcpCorrespondence> correspondences,
                                                              const RobustKernel& kernel) const {
  if (correspondences.size() < min_correspondences() || !target.has_normals()) return std::nullopt;
  // Linearise about a point near the data: about the camera origin, 300 mm
  // away, the rotation and translation columns are nearly collinear.
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  for (const IcpCorrespondence& c : correspondences) pivot += target_point(target, c);
  pivot /= static_cast<double>(correspondences.size());

  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
  double weight_sum = 0.0;
  for (const IcpCorrespondence& c : correspondences) {
    const Eigen::Vector3d p = moved_source[c.source] - pivot;
    const Eigen::Vector3d q = target_point(target, c) - pivot;
    const Eigen::Vector3d n = target.normals()[c.target].cast<double>();
    const double r = (p - q).dot(n);
    const double w = kernel.weight(r);
    if (w <= 0.0) continue;
    Eigen::Matrix<double, 6, 1> j;
    j << p.cross(n), n;
    ata.noalias() += w * j * j.transpose();
    atb.noalias() += w * r * j;
    weight_sum += w;
  }
  if (!(weight_sum > 0.0)) return std::nullopt;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::nullopt;
  // A rank-deficient system (a plane, a cylinder) leaves a motion free: refuse it.
  const auto pivots = ldlt.vectorD();
  if (!(pivots.minCoeff() > 1e-12 * pivots.maxCoeff())) return std::nullopt;
  const Eigen::Matrix<double, 6, 1> x = ldlt.solve(-atb);
  if (!x.allFinite()) return std::nullopt;
  const Eigen::Vector3d omega = x.head<3>();
  const double angle = omega.norm();
  const Quaternion rotation = angle > 0.0 ? Quaternion::from_axis_angle(omega, angle) : Quaternion::identity();
  return RigidTransform::about_pivot(rotation, pivot, x.tail<3>());
}

}  // namespace sparseface
