// Ground truth: a posed frame moved by its ground-truth transform lands on
// the reference surface.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "geometry/kdtree.h"
#include "synth/registration_sets.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

using testing::face_model;

// Median distance from the noise-free face points of `source`, moved by the
// pair's ground truth, to the dense scan of the target pose.
double median_distance_to_target_surface(const FaceSynthesizer& synth, const PairRecord& pair) {
  const PreparedScan scan = synth.prepare(registration_scan_spec(synth, pair.identity_seed, pair.scan));
  const DenseScan dense = synth.dense_scan(scan, pair.target_pose);
  const KdTree tree(dense.points);
  const Eigen::Matrix3d r = pair.truth.rotation.matrix();
  std::vector<double> d;
  for (std::uint32_t i = 0; i < pair.source.count; ++i) {
    if (pair.source.point_flags[i] & (kPointNoisy | kPointOccluder)) continue;
    const Eigen::Vector3d x(pair.source.xyz[i][0], pair.source.xyz[i][1], pair.source.xyz[i][2]);
    const Eigen::Vector3d moved = r * (x - pair.centroid) + pair.truth.translation + pair.centroid;
    d.push_back(std::sqrt(tree.nearest(moved.cast<float>())->distance_sq));
  }
  std::sort(d.begin(), d.end());
  return d.empty() ? 1e9 : d[d.size() / 2];
}

TEST(GroundTruth, StandardPairSourceLandsOnTargetSurface) {
  const FaceSynthesizer synth(face_model());
  for (std::uint64_t s = 0; s < 5; ++s) {
    const auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + s);
    ASSERT_TRUE(pair.ok()) << pair.error().message;
    EXPECT_LT(median_distance_to_target_surface(synth, *pair), 0.5) << "identity " << pair->identity_seed;
  }
}

TEST(GroundTruth, DifficultPairSourceLandsOnTargetSurface) {
  const FaceSynthesizer synth(face_model());
  for (std::uint64_t s = 0; s < 5; ++s) {
    const auto pair = make_registration_pair(synth, RegistrationSet::kDifficult, kDifficultSetFirstIdentity + s);
    ASSERT_TRUE(pair.ok()) << pair.error().message;
    EXPECT_LT(median_distance_to_target_surface(synth, *pair), 0.5) << "identity " << pair->identity_seed;
  }
}

TEST(GroundTruth, WrongTransformDoesNotLandOnSurface) {
  // The check above can fail: a 5 degree error moves points well off the surface.
  const FaceSynthesizer synth(face_model());
  auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity);
  ASSERT_TRUE(pair.ok());
  pair->truth.rotation = Quaternion::from_euler({5.0, 0.0, 0.0}) * pair->truth.rotation;
  EXPECT_GT(median_distance_to_target_surface(synth, *pair), 1.0);
}

}  // namespace
}  // namespace sparseface
