// Normals against surfaces whose normals are known exactly: a tilted plane
// and a sphere, both sampled about as densely as a sparse face frame.
#include "geometry/normals.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace sparseface {
namespace {

// A 3 mm grid on the plane through (0, 0, 300) with unit normal n.
std::vector<Eigen::Vector3f> plane_grid(const Eigen::Vector3f& n) {
  const Eigen::Vector3f u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Eigen::Vector3f> points;
  for (int i = -15; i <= 15; ++i) {
    for (int j = -15; j <= 15; ++j) points.push_back(Eigen::Vector3f(0, 0, 300) + 3.0f * (i * u + j * v));
  }
  return points;
}

TEST(Normals, TiltedPlaneGivesItsNormalFacingTheSensor) {
  // The plane's normal points away from the sensor; the estimate must flip it.
  const Eigen::Vector3f n = Eigen::Vector3f(0.3f, -0.2f, 1.0f).normalized();
  const std::vector<Eigen::Vector3f> points = plane_grid(n);
  const KdTree tree(points);
  std::vector<Eigen::Vector3f> normals(points.size());
  ASSERT_TRUE(estimate_normals(tree, normals).ok());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(normals[i].dot(-n), 1.0f, 1e-5f) << i;
    EXPECT_LE(normals[i].dot(points[i]), 0.0f);
  }
}

TEST(Normals, SphereNormalsAreRadialAndFaceTheSensor) {
  // The near cap of a 60 mm sphere centred at (0, 0, 320), points about 3 mm
  // apart; the outward normal there faces the sensor.
  std::mt19937 rng(7);
  std::normal_distribution<float> g;
  const Eigen::Vector3f centre(0, 0, 320);
  std::vector<Eigen::Vector3f> points;
  while (points.size() < 1000) {
    Eigen::Vector3f d(g(rng), g(rng), g(rng));
    d.normalize();
    if (d.z() > -0.5f) continue;
    points.push_back(centre + 60.0f * d);
  }
  const KdTree tree(points);
  std::vector<Eigen::Vector3f> normals(points.size());
  ASSERT_TRUE(estimate_normals(tree, normals).ok());
  double worst = 1.0, angle_sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f radial = (points[i] - centre).normalized();
    const double cosine = std::min(1.0, static_cast<double>(normals[i].dot(radial)));
    worst = std::min(worst, cosine);
    angle_sum += std::acos(cosine) * 180.0 / M_PI;
    EXPECT_NEAR(normals[i].norm(), 1.0f, 1e-5f);
  }
  // 30 neighbours span about 10 mm of a 60 mm sphere: little bias inside,
  // more at the rim where the neighbourhood is one-sided.
  EXPECT_LT(angle_sum / static_cast<double>(points.size()), 2.0);
  EXPECT_GT(worst, std::cos(10.0 * M_PI / 180.0));
}

TEST(Normals, BadInputIsAnError) {
  const std::vector<Eigen::Vector3f> points = plane_grid(Eigen::Vector3f::UnitZ());
  const KdTree tree(points);
  std::vector<Eigen::Vector3f> wrong_size(points.size() - 1);
  EXPECT_EQ(estimate_normals(tree, wrong_size).error().code, ErrorCode::kInvalidArgument);
  std::vector<Eigen::Vector3f> normals(points.size());
  EXPECT_EQ(estimate_normals(tree, normals, 2).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(estimate_normals(tree, normals, kMaxNormalNeighbors + 1).error().code, ErrorCode::kInvalidArgument);
  const std::vector<Eigen::Vector3f> two(points.begin(), points.begin() + 2);
  const KdTree small(two);
  std::vector<Eigen::Vector3f> n2(2);
  EXPECT_EQ(estimate_normals(small, n2).error().code, ErrorCode::kInvalidArgument);
}

TEST(Normals, CoincidentPointsFaceTheSensorAlongTheRay) {
  const std::vector<Eigen::Vector3f> points(5, Eigen::Vector3f(10, 0, 300));
  const KdTree tree(points);
  std::vector<Eigen::Vector3f> normals(points.size());
  ASSERT_TRUE(estimate_normals(tree, normals).ok());
  EXPECT_NEAR(normals[0].dot(-points[0].normalized()), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace sparseface
