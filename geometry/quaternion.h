// Unit quaternions as PROTOCOLS.md writes rotations: (w, x, y, z), active,
// right-handed, canonical with w >= 0 (q and -q are one rotation; the
// canonical form makes comparisons and the network's regression target
// single-valued).
#pragma once

#include <Eigen/Core>

namespace sparseface {

// Euler angles in degrees in the protocol's convention: roll about z, pitch
// about x, yaw about y (the camera's axes), R = Rz(roll) * Rx(pitch) * Ry(yaw).
struct EulerDegrees {
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
};

struct Quaternion {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  static Quaternion identity() { return {}; }
  // Rotation by angle_rad about a (not necessarily unit, non-zero) axis.
  static Quaternion from_axis_angle(const Eigen::Vector3d& axis, double angle_rad);
  // Nearest unit quaternion of a rotation matrix (Shepperd's method, stable
  // for every angle), canonical.
  static Quaternion from_matrix(const Eigen::Matrix3d& rotation);
  static Quaternion from_euler(const EulerDegrees& euler);

  double norm() const;
  Quaternion normalized() const;
  // Same rotation with w >= 0 (for w == 0 the first non-zero of x, y, z is made positive).
  Quaternion canonical() const;
  Quaternion conjugate() const { return {w, -x, -y, -z}; }
  // Inverse of a unit quaternion (its conjugate), canonical.
  Quaternion inverse() const { return conjugate().canonical(); }

  Eigen::Matrix3d matrix() const;
  EulerDegrees euler() const;
  Eigen::Vector3d rotate(const Eigen::Vector3d& v) const { return matrix() * v; }
  // Rotation angle in radians, in [0, pi].
  double angle() const;
};

// Hamilton product: (a * b) rotates by b first, then by a. Canonical result.
Quaternion operator*(const Quaternion& a, const Quaternion& b);

// Angle of the rotation that takes b to a, 2 acos(|<a, b>|), radians; the
// protocol's rotation error theta_e for a = ground truth, b = prediction.
double angle_between(const Quaternion& a, const Quaternion& b);

// Elementary rotations, angles in degrees.
Eigen::Matrix3d rotation_x_deg(double degrees);
Eigen::Matrix3d rotation_y_deg(double degrees);
Eigen::Matrix3d rotation_z_deg(double degrees);
Eigen::Matrix3d euler_to_matrix(const EulerDegrees& euler);

}  // namespace sparseface
