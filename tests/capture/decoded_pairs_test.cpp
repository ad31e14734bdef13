// Registration pairs of decoded frames (capture/sim/decoded_pairs.h) against
// the ground truth they are built from: the truth transform must carry every
// decoded source point onto the target's true surface (ray-cast in the
// target's posed mesh), a transform a few degrees off must not, the poses
// are the sampled pair's, and the same seed gives the same bytes.
#include "capture/sim/decoded_pairs.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <vector>

#include "capture/sim/ray_caster.h"
#include "common/test_model.h"
#include "synth/poses.h"

namespace sparseface {
namespace {

using testing::face_model;

constexpr std::uint64_t kValidationIdentity = 100'000;  // never a test seed

// The target's true surface: its mesh at its pose, posed independently of
// the maker (a hand-written rotation about the protocol's pivot).
RenderMesh target_surface(const FaceSynthesizer& synth, std::uint64_t identity, const HeadPose& pose) {
  RenderMesh mesh = synth.prepare(registration_scan_spec(synth, identity, 0)).mesh;
  const Eigen::Matrix3d r = pose.rotation().matrix();
  for (Eigen::Vector3f& v : mesh.vertices) {
    v = (r * (v.cast<double>() - kPosePivot) + kPosePivot + pose.translation).cast<float>();
  }
  return mesh;
}

// Median distance along the camera ray from each source point, moved by
// `transform` about the pair's centroid, to the target's true surface.
double median_surface_distance(const PairRecord& pair, const RigidTransform& transform, const RenderMesh& target) {
  const RayCaster caster(target, Eigen::Vector3d::Zero());
  std::vector<double> d;
  for (std::uint32_t i = 0; i < pair.source.count; ++i) {
    const Eigen::Vector3d x(pair.source.xyz[i][0], pair.source.xyz[i][1], pair.source.xyz[i][2]);
    const Eigen::Vector3d y = transform.rotation.matrix() * (x - pair.centroid) + transform.translation + pair.centroid;
    const auto hit = caster.cast(y.normalized());
    d.push_back(hit ? std::abs(y.norm() - hit->distance) : 1e9);
  }
  if (d.empty()) return 1e9;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

class DecodedPairs : public ::testing::TestWithParam<RegistrationSet> {};

TEST_P(DecodedPairs, TruthCarriesTheDecodedSourceOntoTheTargetSurface) {
  const FaceSynthesizer synth(face_model());
  auto maker = DecodedPairMaker::create(SensorConfig{});
  ASSERT_TRUE(maker.ok()) << maker.error().message;
  for (std::uint64_t s = kValidationIdentity; s < kValidationIdentity + 3; ++s) {
    auto pair = (*maker)->make(synth, GetParam(), s);
    ASSERT_TRUE(pair.ok()) << pair.error().message;
    // A face at about 300 mm: about a thousand decoded points a frame (fewer when turned away).
    EXPECT_GT(pair->source.count, 400u);
    EXPECT_GT(pair->target.count, 400u);
    EXPECT_LT(pair->target.count, 1600u);
    // The sampled pair's poses.
    auto sampled = make_registration_pair(synth, GetParam(), s);
    ASSERT_TRUE(sampled.ok());
    EXPECT_EQ(pair->source_pose.euler.yaw, sampled->source_pose.euler.yaw);
    EXPECT_EQ(pair->target_pose.translation, sampled->target_pose.translation);

    const RenderMesh target = target_surface(synth, s, pair->target_pose);
    const double truth = median_surface_distance(*pair, pair->truth, target);
    RigidTransform off = pair->truth;
    off.rotation = Quaternion::from_matrix(
        Eigen::AngleAxisd(3.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        off.rotation.matrix());
    const double wrong = median_surface_distance(*pair, off, target);
    // Decoded depth is good to a few tenths of a millimetre at 300 mm; 3 degrees
    // about the centroid moves points ~50 mm out by ~2.6 mm.
    std::printf(
        "[ decoded  ] %s identity %llu: %u / %u points, median distance to the target surface %.3f mm "
        "(truth), %.3f mm (3 deg off)\n",
        std::string(to_string(GetParam())).c_str(), static_cast<unsigned long long>(s), pair->source.count,
        pair->target.count, truth, wrong);
    EXPECT_LT(truth, 0.5) << s;
    EXPECT_GT(wrong, 1.0) << s;
  }
  EXPECT_EQ((*maker)->frames(), 6u);
}

INSTANTIATE_TEST_SUITE_P(Sets, DecodedPairs, ::testing::Values(RegistrationSet::kStandard, RegistrationSet::kDifficult),
                         [](const auto& test) { return std::string(to_string(test.param)); });

TEST(DecodedPairsSeeds, SameSeedSameBytesAndFramesHaveTheirOwnNoise) {
  const FaceSynthesizer synth(face_model());
  auto a = DecodedPairMaker::create(SensorConfig{});
  auto b = DecodedPairMaker::create(SensorConfig{});
  ASSERT_TRUE(a.ok() && b.ok());
  auto p = (*a)->make(synth, RegistrationSet::kStandard, kValidationIdentity + 7);
  auto q = (*b)->make(synth, RegistrationSet::kStandard, kValidationIdentity + 7);
  ASSERT_TRUE(p.ok() && q.ok());
  ASSERT_EQ(p->source.count, q->source.count);
  EXPECT_EQ(std::memcmp(p->source.xyz, q->source.xyz, sizeof(float) * 3 * p->source.count), 0);
  EXPECT_NE(ir_frame_seed(kValidationIdentity, 0, 0), ir_frame_seed(kValidationIdentity, 0, 1));
  EXPECT_NE(ir_frame_seed(kValidationIdentity, 0, 1), ir_frame_seed(kValidationIdentity + 1, 0, 1));
  // Frame 0 is the sensor protocol's own noise stream of that scan.
  EXPECT_EQ(ir_frame_seed(kValidationIdentity, 0, 0),
            scan_seed(kValidationIdentity, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
}

}  // namespace
}  // namespace sparseface
