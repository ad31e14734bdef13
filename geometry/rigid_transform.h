// A rigid transform x -> R x + t (R as a unit quaternion, t in mm).
#pragma once

#include <Eigen/Core>

#include "geometry/quaternion.h"

namespace sparseface {

struct RigidTransform {
  Quaternion rotation;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  static RigidTransform identity() { return {}; }
  static RigidTransform from_matrix(const Eigen::Matrix4d& m);

  Eigen::Matrix4d matrix() const;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation.matrix() * p + translation; }
  RigidTransform inverse() const;
  // The same motion written about a pivot c: x -> R (x - c) + c + t_about.
  // Returns t_about for this transform.
  Eigen::Vector3d translation_about(const Eigen::Vector3d& pivot) const;
  // Builds x -> R (x - c) + c + t from (R, c, t).
  static RigidTransform about_pivot(const Quaternion& rotation, const Eigen::Vector3d& pivot, const Eigen::Vector3d& t);
};

// (a * b)(x) = a(b(x)).
RigidTransform operator*(const RigidTransform& a, const RigidTransform& b);

}  // namespace sparseface
