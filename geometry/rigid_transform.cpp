#include "geometry/rigid_transform.h"

#include <Eigen/Geometry>

namespace sparseface {

RigidTransform RigidTransform::from_matrix(const Eigen::Matrix4d& m) {
  return {Quaternion::from_matrix(m.topLeftCorner<3, 3>()), m.topRightCorner<3, 1>()};
}

Eigen::Matrix4d RigidTransform::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation.matrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

RigidTransform RigidTransform::inverse() const {
  const Quaternion inv = rotation.inverse();
  return {inv, -(inv.matrix() * translation)};
}

Eigen::Vector3d RigidTransform::translation_about(const Eigen::Vector3d& pivot) const {
  // R x + t = R (x - c) + c + t_about  =>  t_about = t + R c - c.
  return translation + rotation.matrix() * pivot - pivot;
}

RigidTransform RigidTransform::about_pivot(const Quaternion& rotation, const Eigen::Vector3d& pivot,
                                           const Eigen::Vector3d& t) {
  return {rotation, pivot + t - rotation.matrix() * pivot};
}

RigidTransform operator*(const RigidTransform& a, const RigidTransform& b) {
  return {a.rotation * b.rotation, a.rotation.matrix() * b.translation + a.translation};
}

}  // namespace sparseface
