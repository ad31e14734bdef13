// Quaternion against Eigen::Quaterniond and Eigen::AngleAxisd.
#include "geometry/quaternion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace sparseface {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

Eigen::Quaterniond to_eigen(const Quaternion& q) { return {q.w, q.x, q.y, q.z}; }

Quaternion random_quaternion(std::mt19937_64& rng) {
  // Four normals, normalised: uniform on the unit 3-sphere; w may be negative.
  std::normal_distribution<double> normal;
  const Quaternion q{normal(rng), normal(rng), normal(rng), normal(rng)};
  return q.normalized();
}

std::vector<Quaternion> random_quaternions(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Quaternion> qs(n);
  for (Quaternion& q : qs) q = random_quaternion(rng);
  return qs;
}

Eigen::Vector3d random_axis(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

bool is_canonical(const Quaternion& q) {
  if (q.w > 0.0) return true;
  if (q.w < 0.0) return false;
  return q.x > 0.0 || (q.x == 0.0 && (q.y > 0.0 || (q.y == 0.0 && q.z >= 0.0)));
}

// q equals e as a rotation (q or -q), and q is canonical.
void expect_same_rotation(const Quaternion& q, const Eigen::Quaterniond& e, double tol = kTol) {
  const double sign = (q.w * e.w() + q.x * e.x() + q.y * e.y() + q.z * e.z()) < 0.0 ? -1.0 : 1.0;
  EXPECT_NEAR(q.w, sign * e.w(), tol);
  EXPECT_NEAR(q.x, sign * e.x(), tol);
  EXPECT_NEAR(q.y, sign * e.y(), tol);
  EXPECT_NEAR(q.z, sign * e.z(), tol);
  EXPECT_TRUE(is_canonical(q)) << q.w << " " << q.x << " " << q.y << " " << q.z;
}

void expect_matrix_near(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double tol = kTol) {
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), tol) << "\n" << a << "\n---\n" << b;
}

TEST(Quaternion, ProductMatchesEigen) {
  const std::vector<Quaternion> a = random_quaternions(200, 1), b = random_quaternions(200, 2);
  for (std::size_t i = 0; i < a.size(); ++i) expect_same_rotation(a[i] * b[i], to_eigen(a[i]) * to_eigen(b[i]));
}

TEST(Quaternion, ProductRotatesByTheRightFactorFirst) {
  const std::vector<Quaternion> a = random_quaternions(50, 3), b = random_quaternions(50, 4);
  const Eigen::Vector3d v(1.0, -2.0, 0.5);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector3d composed = (a[i] * b[i]).rotate(v);
    EXPECT_LT((composed - a[i].rotate(b[i].rotate(v))).norm(), 1e-12);
  }
}

TEST(Quaternion, InverseMatchesEigen) {
  for (const Quaternion& q : random_quaternions(200, 5)) {
    expect_same_rotation(q.inverse(), to_eigen(q).inverse());
    expect_same_rotation(q * q.inverse(), Eigen::Quaterniond::Identity());
  }
}

TEST(Quaternion, MatrixMatchesEigen) {
  for (const Quaternion& q : random_quaternions(200, 6)) {
    expect_matrix_near(q.matrix(), to_eigen(q).toRotationMatrix());
    const Eigen::Vector3d v(3.0, 1.0, -4.0);
    EXPECT_LT((q.rotate(v) - to_eigen(q) * v).norm(), 1e-12);
  }
}

TEST(Quaternion, FromMatrixRoundTrips) {
  for (const Quaternion& q : random_quaternions(500, 7)) {
    const Quaternion back = Quaternion::from_matrix(q.matrix());
    expect_same_rotation(back, to_eigen(q));
    expect_same_rotation(back, Eigen::Quaterniond(q.matrix()));
  }
}

TEST(Quaternion, FromMatrixRoundTripsNearAndAt180Degrees) {
  std::mt19937_64 rng(8);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d axis = random_axis(rng);
    for (const double angle : {kPi, kPi - 1e-9, kPi - 1e-6, kPi - 1e-3, kPi + 1e-6}) {
      const Eigen::Matrix3d m = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      const Quaternion q = Quaternion::from_matrix(m);
      EXPECT_TRUE(is_canonical(q));
      EXPECT_NEAR(q.norm(), 1.0, 1e-14);
      expect_matrix_near(q.matrix(), m, 1e-12);
      expect_same_rotation(q, Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)), 1e-12);
    }
  }
  // The exact half turns about the axes, where three of Shepperd's four
  // candidates are zero.
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d::UnitX().eval(), Eigen::Vector3d::UnitY().eval(),
                                      Eigen::Vector3d::UnitZ().eval(), Eigen::Vector3d(1, 1, 0).normalized().eval()}) {
    const Eigen::Matrix3d m = Eigen::AngleAxisd(kPi, axis).toRotationMatrix();
    const Quaternion q = Quaternion::from_matrix(m);
    expect_matrix_near(q.matrix(), m);
    EXPECT_NEAR(q.angle(), kPi, 1e-7);
  }
}

TEST(Quaternion, FromMatrixOfIdentityAndSmallAngles) {
  expect_same_rotation(Quaternion::from_matrix(Eigen::Matrix3d::Identity()), Eigen::Quaterniond::Identity());
  std::mt19937_64 rng(9);
  for (int i = 0; i < 100; ++i) {
    const Eigen::AngleAxisd aa(1e-7, random_axis(rng));
    expect_same_rotation(Quaternion::from_matrix(aa.toRotationMatrix()), Eigen::Quaterniond(aa), 1e-12);
  }
}

TEST(Quaternion, AngleBetweenEqualsEigensAngleOfAB) {
  const std::vector<Quaternion> a = random_quaternions(300, 10), b = random_quaternions(300, 11);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double eigen_angle = Eigen::AngleAxisd(to_eigen(a[i]) * to_eigen(b[i]).inverse()).angle();
    EXPECT_NEAR(angle_between(a[i], b[i]), eigen_angle, 1e-9);
    EXPECT_NEAR(angle_between(a[i], b[i]), (a[i] * b[i].inverse()).angle(), 1e-9);
    EXPECT_NEAR(angle_between(a[i], b[i]), angle_between(b[i], a[i]), 1e-12);
    EXPECT_GE(angle_between(a[i], b[i]), 0.0);
    EXPECT_LE(angle_between(a[i], b[i]), kPi);
  }
  // q and -q are one rotation: no angle between them.
  const Quaternion q = a[0];
  EXPECT_NEAR(angle_between(q, Quaternion{-q.w, -q.x, -q.y, -q.z}), 0.0, 1e-7);
  // A known angle: 10 degrees about a random axis.
  std::mt19937_64 rng(12);
  const Quaternion turn = Quaternion::from_axis_angle(random_axis(rng), 10.0 * kPi / 180.0);
  EXPECT_NEAR(angle_between(turn * q, q), 10.0 * kPi / 180.0, 1e-9);
}

TEST(Quaternion, CanonicalHasNonNegativeW) {
  for (const Quaternion& q : random_quaternions(200, 13)) {
    const Quaternion c = q.canonical();
    EXPECT_GE(c.w, 0.0);
    expect_same_rotation(c, to_eigen(q));
    EXPECT_GE(Quaternion::from_axis_angle(Eigen::Vector3d(q.x, q.y, q.z), 2.0 * kPi * q.w).w, 0.0);
  }
  // w == 0: the first non-zero of x, y, z becomes positive.
  const Quaternion c = Quaternion{0.0, 0.0, -0.6, 0.8}.canonical();
  EXPECT_EQ(c.y, 0.6);
  EXPECT_EQ(c.z, -0.8);
  EXPECT_EQ(Quaternion({0.0, -1.0, 0.0, 0.0}).canonical().x, 1.0);
}

TEST(Quaternion, FromAxisAngleMatchesEigen) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> angle(-2.0 * kPi, 2.0 * kPi);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d axis = random_axis(rng) * 3.0;  // not unit on purpose
    const double a = angle(rng);
    const Quaternion q = Quaternion::from_axis_angle(axis, a);
    expect_same_rotation(q, Eigen::Quaterniond(Eigen::AngleAxisd(a, axis.normalized())));
    EXPECT_NEAR(q.angle(), Eigen::AngleAxisd(Eigen::Quaterniond(Eigen::AngleAxisd(a, axis.normalized()))).angle(),
                1e-9);
  }
}

Eigen::Matrix3d eigen_euler(const EulerDegrees& e) {
  const double d = kPi / 180.0;
  return (Eigen::AngleAxisd(e.roll * d, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.pitch * d, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(e.yaw * d, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

TEST(Quaternion, EulerConventionIsRzRxRyInDegrees) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> any(-180.0, 180.0), pitch(-89.0, 89.0);
  for (int i = 0; i < 300; ++i) {
    const EulerDegrees e{any(rng), pitch(rng), any(rng)};
    expect_matrix_near(euler_to_matrix(e), eigen_euler(e));
    expect_matrix_near(Quaternion::from_euler(e).matrix(), eigen_euler(e));
    // Single axes: roll about z, pitch about x, yaw about y.
    expect_matrix_near(rotation_z_deg(e.roll), eigen_euler({e.roll, 0.0, 0.0}));
    expect_matrix_near(rotation_x_deg(e.pitch), eigen_euler({0.0, e.pitch, 0.0}));
    expect_matrix_near(rotation_y_deg(e.yaw), eigen_euler({0.0, 0.0, e.yaw}));
  }
}

TEST(Quaternion, EulerRoundTrips) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> any(-179.0, 179.0), pitch(-89.0, 89.0);
  for (int i = 0; i < 300; ++i) {
    const EulerDegrees e{any(rng), pitch(rng), any(rng)};
    const EulerDegrees back = Quaternion::from_euler(e).euler();
    EXPECT_NEAR(back.roll, e.roll, 1e-9);
    EXPECT_NEAR(back.pitch, e.pitch, 1e-9);
    EXPECT_NEAR(back.yaw, e.yaw, 1e-9);
  }
  // And from a random rotation: euler() then euler_to_matrix gives it back.
  for (const Quaternion& q : random_quaternions(300, 17))
    expect_matrix_near(euler_to_matrix(q.euler()), q.matrix(), 1e-9);
}

TEST(Quaternion, EulerAtGimbalLockKeepsTheRotation) {
  for (const double pitch : {90.0, -90.0}) {
    for (const double roll : {-150.0, -20.0, 0.0, 35.0, 170.0}) {
      for (const double yaw : {-60.0, 0.0, 10.0}) {
        const EulerDegrees e{roll, pitch, yaw};
        const EulerDegrees back = Quaternion::from_euler(e).euler();
        // euler() takes the pitch from asin(R(2,1)); at R(2,1) = 1 - 1e-16
        // (one rounding) asin is off by sqrt(2e-16) = 1.5e-8 rad, so the
        // rotation comes back to 1e-7, not to the 1e-12 of other angles.
        EXPECT_NEAR(back.pitch, pitch, 1e-5);
        expect_matrix_near(euler_to_matrix(back), eigen_euler(e), 1e-7);
      }
    }
  }
}

}  // namespace
}  // namespace sparseface
