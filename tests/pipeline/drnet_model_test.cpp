// The shipped DRNet (models/drnet/drnet.sfnn) on protocol pairs of
// validation identities, against ground truth: two passes and the ICP
// refinement register standard and difficult pairs, the int8 network agrees
// with the fp32 one, and the quality check trusts the results it should.
// (The full figures on the test sets are the model card's, measured by
// `sparseface eval registration`.)
#include <gtest/gtest.h>

#include <filesystem>

#include "common/test_model.h"
#include "pipeline/burst_registration.h"
#include "pipeline/frame_registration.h"
#include "pipeline/nn_pose_network.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

const std::filesystem::path kModel = std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models/drnet/drnet.sfnn";

struct PairErrors {
  double rotation_deg = 0.0;
  double translation_mm = 0.0;
};

PairErrors errors(const PairRecord& pair, const RigidTransform& estimate) {
  PairErrors e;
  e.rotation_deg = angle_between(pair.truth.rotation, estimate.rotation) * 180.0 / 3.14159265358979323846;
  e.translation_mm = (estimate.translation_about(pair.centroid) - pair.truth.translation).norm();
  return e;
}

FrameRegistration make_registration(NetworkPrecision precision, int passes, bool refine) {
  auto net = open_pose_network(kModel, precision);
  EXPECT_TRUE(net.ok()) << net.error().message;
  FrameRegistrationOptions o;
  o.drnet.passes = passes;
  o.refine.enabled = refine;
  auto r = FrameRegistration::create(std::move(net).value(), o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

// Validation identities (PROTOCOLS.md: 100,000..199,999), never test seeds.
constexpr std::uint64_t kFirstIdentity = 190000;
constexpr int kPairs = 12;

TEST(DrnetModel, TwoPassesAndIcpRegisterStandardAndDifficultPairs) {
  const FaceSynthesizer synth(face_model());
  FrameRegistration one = make_registration(NetworkPrecision::kFp32, 1, false);
  FrameRegistration shipped = make_registration(NetworkPrecision::kFp32, 2, true);
  for (auto set : {RegistrationSet::kStandard, RegistrationSet::kDifficult}) {
    double one_pass = 0.0, refined = 0.0;
    for (int k = 0; k < kPairs; ++k) {
      const auto pair = make_registration_pair(synth, set, kFirstIdentity + k);
      ASSERT_TRUE(pair.ok());
      ASSERT_TRUE(one.set_reference(pair->target).ok());
      ASSERT_TRUE(shipped.set_reference(pair->target).ok());
      const auto a = one.register_frame(pair->source);
      const auto b = shipped.register_frame(pair->source);
      ASSERT_TRUE(a.ok() && b.ok());
      const PairErrors ea = errors(*pair, a->transform), eb = errors(*pair, b->transform);
      one_pass += ea.rotation_deg;
      refined += eb.rotation_deg;
      EXPECT_LT(eb.rotation_deg, 5.0) << to_string(set) << " identity " << pair->identity_seed;
      EXPECT_LT(eb.translation_mm, 5.0) << to_string(set) << " identity " << pair->identity_seed;
      EXPECT_TRUE(b->quality.trusted) << to_string(set) << " identity " << pair->identity_seed;
    }
    // DRNet alone gets near (a few degrees); the refinement gets close.
    EXPECT_LT(one_pass / kPairs, 10.0) << to_string(set);
    EXPECT_LT(refined / kPairs, 1.0) << to_string(set);
    EXPECT_LT(refined, one_pass) << to_string(set);
  }
}

TEST(DrnetModel, Int8AgreesWithFp32) {
  const FaceSynthesizer synth(face_model());
  FrameRegistration fp32 = make_registration(NetworkPrecision::kFp32, 2, false);
  FrameRegistration int8 = make_registration(NetworkPrecision::kInt8, 2, false);
  double diff = 0.0;
  for (int k = 0; k < kPairs; ++k) {
    const auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kFirstIdentity + k);
    ASSERT_TRUE(pair.ok());
    ASSERT_TRUE(fp32.set_reference(pair->target).ok());
    ASSERT_TRUE(int8.set_reference(pair->target).ok());
    const auto a = fp32.register_frame(pair->source);
    const auto b = int8.register_frame(pair->source);
    ASSERT_TRUE(a.ok() && b.ok());
    diff += angle_between(a->transform.rotation, b->transform.rotation) * 180.0 / 3.14159265358979323846;
  }
  EXPECT_LT(diff / kPairs, 1.0);
}

TEST(DrnetModel, BurstOfASequenceIsRegisteredAndFused) {
  const FaceSynthesizer synth(face_model());
  auto net = open_pose_network(kModel, NetworkPrecision::kFp32);
  ASSERT_TRUE(net.ok());
  auto burst = BurstRegistration::create(std::move(net).value());
  ASSERT_TRUE(burst.ok());
  for (std::uint64_t identity : {kFirstIdentity + 100, kFirstIdentity + 101}) {
    const auto seq = make_protocol_sequence(synth, identity);
    ASSERT_TRUE(seq.ok());
    FusedCloud cloud;
    const auto r = burst->run(seq->frames, cloud);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->verdict, BurstVerdict::kFused);
    const RigidTransform reference = seq->poses[0].transform();
    for (std::size_t k = 1; k < seq->frames.size(); ++k) {
      const RigidTransform truth = reference * seq->poses[k].transform().inverse();
      const double deg = angle_between(truth.rotation, r->registration[k].transform.rotation) * 180.0 / 3.14159265358979323846;
      EXPECT_LT(deg, 3.0) << "identity " << identity << " frame " << k;
    }
    EXPECT_GT(cloud.points.size(), 4000u);
  }
}

}  // namespace
}  // namespace sparseface
