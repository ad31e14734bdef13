// ICP against ground truth: exact recovery of a known motion, the protocol's
// standard pairs against the synthesiser's truth, robust kernels and
// trimming against outliers, the stopping criteria, bad input, and no
// allocation per alignment.
#include "geometry/icp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "synth/registration_sets.h"

// align() makes no heap allocation: tests/common/allocation_counter.h counts them.
#include "tests/common/allocation_counter.h"

namespace sparseface {
namespace {

using testing::face_model;

double rotation_error_deg(const Quaternion& truth, const Quaternion& estimate) {
  return angle_between(truth, estimate) * 180.0 / M_PI;
}

// A known motion of one cloud: source = motion^-1(target), so every source
// point has an exact partner.
struct KnownMotion {
  std::vector<Eigen::Vector3f> target;
  std::vector<Eigen::Vector3f> source;
  RigidTransform motion;  // source -> target
};

KnownMotion known_motion_cloud() {
  const FaceSynthesizer synth(face_model());
  auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + 3);
  EXPECT_TRUE(pair.ok());
  KnownMotion k;
  // Centred on the origin: float coordinates of 300 mm round to 2e-5 mm,
  // which alone would keep the recovery from 1e-6.
  const Eigen::Vector3f c = pair->centroid.cast<float>();
  for (const Eigen::Vector3f& p : frame_points(pair->target)) k.target.push_back(p - c);
  k.motion =
      RigidTransform::about_pivot(Quaternion::from_euler({4.0, -3.0, 5.0}), Eigen::Vector3d::Zero(), {2.0, -1.5, 3.0});
  const RigidTransform back = k.motion.inverse();
  for (const Eigen::Vector3f& q : k.target) k.source.push_back(back.apply(q.cast<double>()).cast<float>());
  return k;
}

TEST(Icp, KnownMotionOfOneCloudIsRecoveredExactly) {
  const KnownMotion k = known_motion_cloud();
  IcpTarget target;
  ASSERT_TRUE(target.prepare(k.target).ok());
  IcpAligner aligner;
  const PointToPointEstimator point;
  const PointToPlaneEstimator plane;
  for (const TransformationEstimator* e :
       {static_cast<const TransformationEstimator*>(&point), static_cast<const TransformationEstimator*>(&plane)}) {
    auto r = aligner.align(k.source, target, *e, {}, centroid_initial_guess(k.source, target));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r->converged) << e->name();
    EXPECT_LT(rotation_error_deg(k.motion.rotation, r->transform.rotation), 1e-6) << e->name();
    EXPECT_LT((k.motion.translation - r->transform.translation).norm(), 1e-6) << e->name();
    EXPECT_DOUBLE_EQ(r->fitness, 1.0);
    EXPECT_LT(r->inlier_rmse_mm, 1e-4);
  }
}

TEST(Icp, PointToPlaneFindsTheTruthOnStandardPairs) {
  const FaceSynthesizer synth(face_model());
  IcpTarget target;
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  double rotation_sum = 0.0, translation_sum = 0.0;
  const int pairs = 20;
  for (int i = 0; i < pairs; ++i) {
    auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + i);
    ASSERT_TRUE(pair.ok());
    ASSERT_TRUE(target.prepare(pair->target).ok());
    auto r = aligner.align(pair->source, target, plane);
    ASSERT_TRUE(r.ok()) << r.error().message;
    rotation_sum += rotation_error_deg(pair->truth.rotation, r->transform.rotation);
    translation_sum += (pair->truth.translation - r->transform.translation_about(pair->centroid)).norm();
  }
  EXPECT_LT(rotation_sum / pairs, 0.5);
  EXPECT_LT(translation_sum / pairs, 0.5);
}

TEST(Icp, ProjectiveGridRefinementFromACloseStartMatchesTheKdTree) {
  // From about a degree and a millimetre off (what a network gives), a few
  // grid iterations land where the KD-tree's do.
  const FaceSynthesizer synth(face_model());
  IcpTarget target;
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  double grid_error = 0.0, tree_error = 0.0;
  for (int i = 0; i < 10; ++i) {
    auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + 100 + i);
    ASSERT_TRUE(pair.ok());
    ASSERT_TRUE(target.prepare(pair->target).ok());
    const RigidTransform truth =
        RigidTransform::about_pivot(pair->truth.rotation, pair->centroid, pair->truth.translation);
    const RigidTransform start =
        RigidTransform::about_pivot(Quaternion::from_euler({0.7, -0.6, 0.5}), pair->centroid, {0.8, -0.6, 0.5}) * truth;
    IcpOptions grid, tree;
    grid.search = CorrespondenceSearch::kProjectiveGrid;
    grid.criteria.max_iterations = tree.criteria.max_iterations = 5;
    auto a = aligner.align(pair->source, target, plane, grid, start);
    auto b = aligner.align(pair->source, target, plane, tree, start);
    ASSERT_TRUE(a.ok() && b.ok());
    grid_error += rotation_error_deg(pair->truth.rotation, a->transform.rotation);
    tree_error += rotation_error_deg(pair->truth.rotation, b->transform.rotation);
    EXPECT_LT(rotation_error_deg(a->transform.rotation, b->transform.rotation), 0.3) << i;
  }
  EXPECT_LT(grid_error / 10, 0.4);
  EXPECT_LT(grid_error, tree_error * 1.2);
}

TEST(Icp, WithoutIcpTheInitialGuessIsFarFromTheTruth) {
  // The test above can fail: the centroid guess alone is tens of degrees off.
  const FaceSynthesizer synth(face_model());
  auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity);
  ASSERT_TRUE(pair.ok());
  EXPECT_GT(rotation_error_deg(pair->truth.rotation, Quaternion::identity()), 5.0);
}

TEST(Icp, RobustKernelsAndTrimmingResistOutliers) {
  KnownMotion k = known_motion_cloud();
  // A fifth of the source points moved 10 mm towards the sensor (a hand or
  // hair in front of the face), chosen at random.
  std::mt19937 rng(3);
  for (std::size_t i = 0; i < k.source.size(); ++i) {
    if (rng() % 5 == 0) k.source[i].z() -= 10.0f;
  }
  IcpTarget target;
  ASSERT_TRUE(target.prepare(k.target).ok());
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  auto error_with = [&](const IcpOptions& o) {
    auto r = aligner.align(k.source, target, plane, o, centroid_initial_guess(k.source, target));
    EXPECT_TRUE(r.ok());
    return (k.motion.translation_about(target.centroid()) - r->transform.translation_about(target.centroid())).norm() +
           rotation_error_deg(k.motion.rotation, r->transform.rotation);
  };
  const double plain = error_with({});
  IcpOptions huber, tukey, trim;
  huber.kernel = RobustKernel::huber(1.0);
  tukey.kernel = RobustKernel::tukey(3.0);
  trim.trim_share = 0.3;
  EXPECT_GT(plain, 0.5);
  EXPECT_LT(error_with(huber), 0.5 * plain);
  EXPECT_LT(error_with(tukey), 0.05);
  EXPECT_LT(error_with(trim), 0.05);
}

TEST(Icp, StopsAtTheCriteria) {
  const FaceSynthesizer synth(face_model());
  // A pair whose ICP settles (on many, point-to-plane ends in a two-state
  // cycle of correspondences and runs to the iteration limit, as Open3D's does).
  auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + 2);
  ASSERT_TRUE(pair.ok());
  IcpTarget target;
  ASSERT_TRUE(target.prepare(pair->target).ok());
  IcpAligner aligner;
  const PointToPlaneEstimator plane;

  auto full = aligner.align(pair->source, target, plane);
  ASSERT_TRUE(full.ok());
  EXPECT_TRUE(full->converged);
  ASSERT_GT(full->iterations, 2u);
  ASSERT_LT(full->iterations, 50u);

  // One iteration fewer than it needed: stopped by the count, not converged.
  IcpOptions capped;
  capped.criteria.max_iterations = full->iterations - 1;
  auto cut = aligner.align(pair->source, target, plane, capped);
  ASSERT_TRUE(cut.ok());
  EXPECT_FALSE(cut->converged);
  EXPECT_EQ(cut->iterations, full->iterations - 1);

  // A lax relative criterion stops earlier.
  IcpOptions lax;
  lax.criteria.relative_fitness = 0.5;
  lax.criteria.relative_rmse = 0.5;
  auto early = aligner.align(pair->source, target, plane, lax);
  ASSERT_TRUE(early.ok());
  EXPECT_TRUE(early->converged);
  EXPECT_LT(early->iterations, full->iterations);

  // A shorter reach finds fewer correspondences.
  IcpOptions near;
  near.criteria.max_correspondence_distance_mm = 1.0f;
  auto short_reach = aligner.align(pair->source, target, plane, near, full->transform);
  ASSERT_TRUE(short_reach.ok());
  EXPECT_LT(short_reach->correspondences, full->correspondences);
}

TEST(Icp, BadInputIsAnError) {
  const KnownMotion k = known_motion_cloud();
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  const PointToPointEstimator point;
  IcpTarget unprepared;
  EXPECT_EQ(aligner.align(k.source, unprepared, point, {}, {}).error().code, ErrorCode::kInvalidArgument);
  IcpTarget no_normals;
  ASSERT_TRUE(no_normals.prepare(k.target, false).ok());
  EXPECT_EQ(aligner.align(k.source, no_normals, plane, {}, {}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_TRUE(aligner.align(k.source, no_normals, point, {}, {}).ok());
  EXPECT_EQ(aligner.align(std::span<const Eigen::Vector3f>(), no_normals, point, {}, {}).error().code,
            ErrorCode::kInvalidArgument);
  std::vector<Eigen::Vector3f> nan = k.source;
  nan[5].x() = std::nanf("");
  EXPECT_EQ(aligner.align(nan, no_normals, point, {}, {}).error().code, ErrorCode::kInvalidArgument);
  IcpOptions bad;
  bad.trim_share = 1.0;
  EXPECT_EQ(aligner.align(k.source, no_normals, point, bad, {}).error().code, ErrorCode::kInvalidArgument);
  bad = {};
  bad.criteria.max_correspondence_distance_mm = 0.0f;
  EXPECT_EQ(aligner.align(k.source, no_normals, point, bad, {}).error().code, ErrorCode::kInvalidArgument);
  bad = {};
  bad.kernel = RobustKernel::tukey(0.0);
  EXPECT_EQ(aligner.align(k.source, no_normals, point, bad, {}).error().code, ErrorCode::kInvalidArgument);
  // A metre away: nothing within reach.
  RigidTransform away;
  away.translation = {0.0, 0.0, 1000.0};
  EXPECT_EQ(aligner.align(k.source, no_normals, point, {}, away).error().code, ErrorCode::kOutOfRange);
  // A frame that fails its checks.
  SparseFrame frame;
  frame.count = kSparseFrameCapacity + 1;
  EXPECT_EQ(aligner.align(frame, no_normals, point).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(unprepared.prepare(frame).error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(unprepared.prepared());
}

TEST(Icp, AlignAllocatesNothingOnceTheTargetIsPrepared) {
  const KnownMotion k = known_motion_cloud();
  IcpTarget target;
  ASSERT_TRUE(target.prepare(k.target).ok());
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  IcpOptions trimmed;
  trimmed.trim_share = 0.1;
  trimmed.kernel = RobustKernel::tukey(5.0);
  const RigidTransform initial = centroid_initial_guess(k.source, target);
  const std::size_t before = testing::heap_allocations();
  const bool ok = aligner.align(k.source, target, plane, trimmed, initial).ok();
  const std::size_t after = testing::heap_allocations();
  EXPECT_TRUE(ok);
  EXPECT_EQ(after - before, 0u);
}

}  // namespace
}  // namespace sparseface
