// The project's ICP and Open3D's, run with the same protocol settings on the
// same standard pairs, land on the same transform; and Open3D's is accurate
// against the synthesiser's truth (so the agreement is not two wrong answers).
#include "baselines/open3d/open3d_icp.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "geometry/icp.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

double degrees(double radians) { return radians * 180.0 / M_PI; }

TEST(Open3dIcp, AgreesWithOursOnStandardPairs) {
  const FaceSynthesizer synth(face_model());
  IcpTarget target;
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  const PointToPointEstimator point;
  double rotation_gap_sum = 0.0, translation_gap_sum = 0.0;
  for (int i = 0; i < 10; ++i) {
    auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + i);
    ASSERT_TRUE(pair.ok());
    const auto source = frame_points(pair->source);
    const auto target_points = frame_points(pair->target);
    ASSERT_TRUE(target.prepare(target_points).ok());
    const Eigen::Vector3d c = pair->centroid;

    auto ours = aligner.align(pair->source, target, plane);
    auto theirs = open3d_icp(source, target_points, Open3dIcpMethod::kPointToPlane);
    ASSERT_TRUE(ours.ok() && theirs.ok());
    // Where ICP ends in a two-state cycle of correspondences (pair 7), the
    // two may stop in different states: a few hundredths apart.
    const double rotation_gap = degrees(angle_between(ours->transform.rotation, theirs->transform.rotation));
    const double translation_gap =
        (ours->transform.translation_about(c) - theirs->transform.translation_about(c)).norm();
    EXPECT_LT(rotation_gap, 0.1) << i;
    EXPECT_LT(translation_gap, 0.15) << i;
    rotation_gap_sum += rotation_gap;
    translation_gap_sum += translation_gap;
    EXPECT_LT(degrees(angle_between(pair->truth.rotation, theirs->transform.rotation)), 1.0) << i;
    EXPECT_NEAR(ours->fitness, theirs->fitness, 0.01) << i;

    auto ours_point = aligner.align(pair->source, target, point);
    auto theirs_point = open3d_icp(source, target_points, Open3dIcpMethod::kPointToPoint);
    ASSERT_TRUE(ours_point.ok() && theirs_point.ok());
    EXPECT_LT(degrees(angle_between(ours_point->transform.rotation, theirs_point->transform.rotation)), 0.1) << i;
  }
  EXPECT_LT(rotation_gap_sum / 10, 0.02);
  EXPECT_LT(translation_gap_sum / 10, 0.03);
}

TEST(Open3dIcp, BadInputIsAnError) {
  const std::vector<Eigen::Vector3f> two(2, Eigen::Vector3f(0, 0, 300));
  std::vector<Eigen::Vector3f> cloud(50, Eigen::Vector3f(0, 0, 300));
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud[i].x() += static_cast<float>(i);
  EXPECT_EQ(open3d_icp(two, cloud, Open3dIcpMethod::kPointToPoint).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(open3d_icp(cloud, two, Open3dIcpMethod::kPointToPlane).error().code, ErrorCode::kInvalidArgument);
  cloud[3].y() = std::nanf("");
  EXPECT_EQ(open3d_icp(cloud, cloud, Open3dIcpMethod::kPointToPoint).error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace sparseface
