#include "geometry/quaternion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sparseface {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

}  // namespace

Quaternion Quaternion::from_axis_angle(const Eigen::Vector3d& axis, double angle_rad) {
  const Eigen::Vector3d unit = axis.normalized();
  const double s = std::sin(0.5 * angle_rad);
  return Quaternion{std::cos(0.5 * angle_rad), s * unit.x(), s * unit.y(), s * unit.z()}.canonical();
}

Quaternion Quaternion::from_matrix(const Eigen::Matrix3d& m) {
  // Shepperd: pick the largest of 4w^2, 4x^2, 4y^2, 4z^2 to divide by.
  const double trace = m.trace();
  Quaternion q;
  if (trace >= m(0, 0) && trace >= m(1, 1) && trace >= m(2, 2)) {
    const double r = std::sqrt(1.0 + trace);
    const double s = 0.5 / r;
    q = {0.5 * r, (m(2, 1) - m(1, 2)) * s, (m(0, 2) - m(2, 0)) * s, (m(1, 0) - m(0, 1)) * s};
  } else if (m(0, 0) >= m(1, 1) && m(0, 0) >= m(2, 2)) {
    const double r = std::sqrt(std::max(0.0, 1.0 + m(0, 0) - m(1, 1) - m(2, 2)));
    const double s = 0.5 / r;
    q = {(m(2, 1) - m(1, 2)) * s, 0.5 * r, (m(0, 1) + m(1, 0)) * s, (m(0, 2) + m(2, 0)) * s};
  } else if (m(1, 1) >= m(2, 2)) {
    const double r = std::sqrt(std::max(0.0, 1.0 - m(0, 0) + m(1, 1) - m(2, 2)));
    const double s = 0.5 / r;
    q = {(m(0, 2) - m(2, 0)) * s, (m(0, 1) + m(1, 0)) * s, 0.5 * r, (m(1, 2) + m(2, 1)) * s};
  } else {
    const double r = std::sqrt(std::max(0.0, 1.0 - m(0, 0) - m(1, 1) + m(2, 2)));
    const double s = 0.5 / r;
    q = {(m(1, 0) - m(0, 1)) * s, (m(0, 2) + m(2, 0)) * s, (m(1, 2) + m(2, 1)) * s, 0.5 * r};
  }
  return q.normalized().canonical();
}

Quaternion Quaternion::from_euler(const EulerDegrees& e) {
  const Quaternion rz = from_axis_angle(Eigen::Vector3d::UnitZ(), e.roll * kDegToRad);
  const Quaternion rx = from_axis_angle(Eigen::Vector3d::UnitX(), e.pitch * kDegToRad);
  const Quaternion ry = from_axis_angle(Eigen::Vector3d::UnitY(), e.yaw * kDegToRad);
  return rz * rx * ry;
}

double Quaternion::norm() const { return std::sqrt(w * w + x * x + y * y + z * z); }

Quaternion Quaternion::normalized() const {
  const double n = norm();
  return {w / n, x / n, y / n, z / n};
}

Quaternion Quaternion::canonical() const {
  bool flip = w < 0.0;
  if (w == 0.0) {
    flip = x < 0.0 || (x == 0.0 && (y < 0.0 || (y == 0.0 && z < 0.0)));
  }
  return flip ? Quaternion{-w, -x, -y, -z} : *this;
}

Eigen::Matrix3d Quaternion::matrix() const {
  Eigen::Matrix3d m;
  m << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y), 2 * (x * y + w * z), 1 - 2 * (x * x + z * z),
      2 * (y * z - w * x), 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return m;
}

EulerDegrees Quaternion::euler() const {
  // R = Rz(a) Rx(b) Ry(c) has R(2,1) = sin b, R(0,1) = -sin a cos b,
  // R(1,1) = cos a cos b, R(2,0) = -cos b sin c, R(2,2) = cos b cos c.
  const Eigen::Matrix3d m = matrix();
  const double sin_pitch = std::clamp(m(2, 1), -1.0, 1.0);
  EulerDegrees e;
  e.pitch = std::asin(sin_pitch) * kRadToDeg;
  if (std::abs(sin_pitch) < 1.0 - 1e-12) {
    e.roll = std::atan2(-m(0, 1), m(1, 1)) * kRadToDeg;
    e.yaw = std::atan2(-m(2, 0), m(2, 2)) * kRadToDeg;
  } else {
    // Gimbal lock (pitch = +-90): only roll +- yaw is defined; put it in roll.
    e.roll = std::atan2(m(1, 0), m(0, 0)) * kRadToDeg;
    e.yaw = 0.0;
  }
  return e;
}

double Quaternion::angle() const { return 2.0 * std::acos(std::clamp(std::abs(w) / norm(), 0.0, 1.0)); }

Quaternion operator*(const Quaternion& a, const Quaternion& b) {
  return Quaternion{a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                    a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w}
      .canonical();
}

double angle_between(const Quaternion& a, const Quaternion& b) {
  // q_e = a * b^-1; its w is the 4-d dot product of a and b.
  const double dot = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
  return 2.0 * std::acos(std::clamp(std::abs(dot) / (a.norm() * b.norm()), 0.0, 1.0));
}

Eigen::Matrix3d rotation_x_deg(double degrees) {
  const double c = std::cos(degrees * kDegToRad), s = std::sin(degrees * kDegToRad);
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}

Eigen::Matrix3d rotation_y_deg(double degrees) {
  const double c = std::cos(degrees * kDegToRad), s = std::sin(degrees * kDegToRad);
  Eigen::Matrix3d m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}

Eigen::Matrix3d rotation_z_deg(double degrees) {
  const double c = std::cos(degrees * kDegToRad), s = std::sin(degrees * kDegToRad);
  Eigen::Matrix3d m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

Eigen::Matrix3d euler_to_matrix(const EulerDegrees& e) {
  return rotation_z_deg(e.roll) * rotation_x_deg(e.pitch) * rotation_y_deg(e.yaw);
}

}  // namespace sparseface
