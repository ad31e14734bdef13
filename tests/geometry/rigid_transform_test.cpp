// RigidTransform against 4x4 matrices built with Eigen.
#include "geometry/rigid_transform.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <random>

namespace sparseface {
namespace {

RigidTransform random_transform(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> mm(-50.0, 50.0);
  const Quaternion q = Quaternion{normal(rng), normal(rng), normal(rng), normal(rng)}.normalized().canonical();
  return {q, Eigen::Vector3d(mm(rng), mm(rng), mm(rng) + 300.0)};
}

Eigen::Vector3d random_point(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mm(-100.0, 100.0);
  return {mm(rng), mm(rng), mm(rng) + 300.0};
}

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-9) {
  EXPECT_LT((a - b).norm(), tol) << a.transpose() << " vs " << b.transpose();
}

TEST(RigidTransform, ApplyMatchesTheMatrix) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 100; ++i) {
    const RigidTransform t = random_transform(rng);
    const Eigen::Vector3d p = random_point(rng);
    expect_near(t.apply(p), (t.matrix() * p.homogeneous()).head<3>());
    const Eigen::Quaterniond e(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z);
    expect_near(t.apply(p), e * p + t.translation);
  }
}

TEST(RigidTransform, InverseUndoesTheTransform) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 100; ++i) {
    const RigidTransform t = random_transform(rng);
    const Eigen::Vector3d p = random_point(rng);
    expect_near(t.inverse().apply(t.apply(p)), p);
    expect_near(t.apply(t.inverse().apply(p)), p);
    EXPECT_LT((t.inverse().matrix() - t.matrix().inverse()).cwiseAbs().maxCoeff(), 1e-9);
    const RigidTransform identity = t * t.inverse();
    EXPECT_LT(angle_between(identity.rotation, Quaternion::identity()), 1e-7);
    expect_near(identity.translation, Eigen::Vector3d::Zero());
  }
}

TEST(RigidTransform, CompositionAppliesTheRightOperandFirst) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const RigidTransform a = random_transform(rng), b = random_transform(rng);
    const Eigen::Vector3d p = random_point(rng);
    expect_near((a * b).apply(p), a.apply(b.apply(p)));
    EXPECT_LT(((a * b).matrix() - a.matrix() * b.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(RigidTransform, FromMatrixRoundTrips) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 100; ++i) {
    const RigidTransform t = random_transform(rng);
    const RigidTransform back = RigidTransform::from_matrix(t.matrix());
    EXPECT_LT(angle_between(back.rotation, t.rotation), 1e-7);
    EXPECT_GE(back.rotation.w, 0.0);
    expect_near(back.translation, t.translation);
  }
}

TEST(RigidTransform, AboutPivotAndTranslationAboutAreInverse) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 100; ++i) {
    const RigidTransform base = random_transform(rng);
    const Eigen::Vector3d pivot = random_point(rng), t = random_point(rng) - Eigen::Vector3d(0, 0, 300);
    const Eigen::Vector3d p = random_point(rng);
    const Eigen::Matrix3d r = base.rotation.matrix();

    // x -> R (x - c) + c + t.
    const RigidTransform about = RigidTransform::about_pivot(base.rotation, pivot, t);
    expect_near(about.apply(p), r * (p - pivot) + pivot + t);
    expect_near(about.translation_about(pivot), t);

    // translation_about rewrites the same motion about the pivot.
    const Eigen::Vector3d t_about = base.translation_about(pivot);
    expect_near(r * (p - pivot) + pivot + t_about, base.apply(p));
    const RigidTransform rebuilt = RigidTransform::about_pivot(base.rotation, pivot, t_about);
    expect_near(rebuilt.translation, base.translation);
  }
  // A rotation about the pivot leaves the pivot where it is.
  const Eigen::Vector3d nose(3.0, -5.0, 290.0);
  const RigidTransform turn = RigidTransform::about_pivot(Quaternion::from_axis_angle(Eigen::Vector3d::UnitY(), 0.3),
                                                          nose, Eigen::Vector3d::Zero());
  expect_near(turn.apply(nose), nose);
}

}  // namespace
}  // namespace sparseface
