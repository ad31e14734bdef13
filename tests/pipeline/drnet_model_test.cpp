// The shipped DRNet (models/drnet/drnet.sfnn) on protocol pairs of
// validation identities, against ground truth: two passes and the ICP
// refinement register standard and difficult pairs, the int8 network agrees
// with the fp32 one, and the quality check trusts the results it should.
// (The full figures on the test sets are the model card's, measured by
// `sparseface eval registration`.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "common/test_model.h"
#include "pipeline/burst_registration.h"
#include "pipeline/frame_registration.h"
#include "pipeline/nn_inference_network.h"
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
  auto net = open_inference_network(kModel, precision);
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

// Bounds: about twice what these pairs measure (printed below), so a
// regression fails (bench/README.md, "Margins of the tests"; the model
// card holds the figures on the test pairs of each set).
struct SetBounds {
  double one_pass_mean_deg, refined_mean_deg, refined_pair_deg, refined_pair_mm;
};
constexpr SetBounds kStandardBounds{1.5, 0.2, 0.4, 0.5};
constexpr SetBounds kDifficultBounds{3.0, 0.3, 0.7, 1.2};

TEST(DrnetModel, TwoPassesAndIcpRegisterStandardAndDifficultPairs) {
  const FaceSynthesizer synth(face_model());
  FrameRegistration one = make_registration(NetworkPrecision::kFp32, 1, false);
  FrameRegistration fp32 = make_registration(NetworkPrecision::kFp32, 2, true);
  FrameRegistration shipped = make_registration(NetworkPrecision::kInt8, 2, true);
  for (auto set : {RegistrationSet::kStandard, RegistrationSet::kDifficult}) {
    const SetBounds& bound = set == RegistrationSet::kStandard ? kStandardBounds : kDifficultBounds;
    double one_pass = 0.0, refined = 0.0, refined_int8 = 0.0, worst_deg = 0.0, worst_mm = 0.0;
    for (int k = 0; k < kPairs; ++k) {
      const auto pair = make_registration_pair(synth, set, kFirstIdentity + k);
      ASSERT_TRUE(pair.ok());
      ASSERT_TRUE(one.set_reference(pair->target).ok());
      ASSERT_TRUE(fp32.set_reference(pair->target).ok());
      ASSERT_TRUE(shipped.set_reference(pair->target).ok());
      const auto a = one.register_frame(pair->source);
      const auto b = fp32.register_frame(pair->source);
      const auto c = shipped.register_frame(pair->source);
      ASSERT_TRUE(a.ok() && b.ok() && c.ok());
      const PairErrors ea = errors(*pair, a->transform), eb = errors(*pair, b->transform),
                       ec = errors(*pair, c->transform);
      one_pass += ea.rotation_deg;
      refined += eb.rotation_deg;
      refined_int8 += ec.rotation_deg;
      for (const PairErrors& e : {eb, ec}) {
        worst_deg = std::max(worst_deg, e.rotation_deg);
        worst_mm = std::max(worst_mm, e.translation_mm);
        EXPECT_LT(e.rotation_deg, bound.refined_pair_deg) << to_string(set) << " identity " << pair->identity_seed;
        EXPECT_LT(e.translation_mm, bound.refined_pair_mm) << to_string(set) << " identity " << pair->identity_seed;
      }
      EXPECT_TRUE(b->quality.trusted) << to_string(set) << " identity " << pair->identity_seed;
      EXPECT_TRUE(c->quality.trusted) << to_string(set) << " identity " << pair->identity_seed;
    }
    std::printf(
        "[ drnet    ] %s, %d pairs: one pass mean %.3f deg; 2 passes + ICP mean %.3f deg (fp32), %.3f deg "
        "(int8, shipped); worst pair %.3f deg, %.3f mm\n",
        std::string(to_string(set)).c_str(), kPairs, one_pass / kPairs, refined / kPairs, refined_int8 / kPairs,
        worst_deg, worst_mm);
    // DRNet alone gets near (a degree or two); the refinement gets close.
    EXPECT_LT(one_pass / kPairs, bound.one_pass_mean_deg) << to_string(set);
    EXPECT_LT(refined / kPairs, bound.refined_mean_deg) << to_string(set);
    EXPECT_LT(refined_int8 / kPairs, bound.refined_mean_deg) << to_string(set);
    EXPECT_LT(refined, 0.3 * one_pass) << to_string(set);
  }
}

// int8 against fp32, two passes without the refinement (where the int8
// error shows; the refinement hides it: see the model card). Two figures:
// the angle between the two estimates of each pair, and the gap between
// their mean errors.
// Bounds about twice the measured (bench/README.md, "Margins of the tests").
constexpr double kInt8AngleMeanDeg = 0.33;  // mean angle between the int8 and fp32 estimates
constexpr double kInt8AnglePairDeg = 0.6;   // the largest of one pair
constexpr double kInt8GapDeg = 0.06;        // |mean error int8 - mean error fp32|

TEST(DrnetModel, Int8AgreesWithFp32) {
  const FaceSynthesizer synth(face_model());
  FrameRegistration fp32 = make_registration(NetworkPrecision::kFp32, 2, false);
  FrameRegistration int8 = make_registration(NetworkPrecision::kInt8, 2, false);
  double diff = 0.0, worst = 0.0, error_fp32 = 0.0, error_int8 = 0.0;
  for (int k = 0; k < kPairs; ++k) {
    const auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kFirstIdentity + k);
    ASSERT_TRUE(pair.ok());
    ASSERT_TRUE(fp32.set_reference(pair->target).ok());
    ASSERT_TRUE(int8.set_reference(pair->target).ok());
    const auto a = fp32.register_frame(pair->source);
    const auto b = int8.register_frame(pair->source);
    ASSERT_TRUE(a.ok() && b.ok());
    const double angle = angle_between(a->transform.rotation, b->transform.rotation) * 180.0 / 3.14159265358979323846;
    diff += angle;
    worst = std::max(worst, angle);
    error_fp32 += errors(*pair, a->transform).rotation_deg;
    error_int8 += errors(*pair, b->transform).rotation_deg;
    EXPECT_LT(angle, kInt8AnglePairDeg) << "identity " << pair->identity_seed;
  }
  const double gap = (error_int8 - error_fp32) / kPairs;
  std::printf(
      "[ drnet    ] int8 vs fp32, 2 passes, %d standard pairs: angle between them mean %.4f deg, worst %.4f deg; "
      "mean error fp32 %.4f deg, int8 %.4f deg (gap %+.4f deg)\n",
      kPairs, diff / kPairs, worst, error_fp32 / kPairs, error_int8 / kPairs, gap);
  EXPECT_LT(diff / kPairs, kInt8AngleMeanDeg);
  EXPECT_LT(std::abs(gap), kInt8GapDeg);
}

// Bounds about twice the measured (bench/README.md, "Margins of the tests").
constexpr double kBurstFrameDeg = 0.3;

TEST(DrnetModel, BurstOfASequenceIsRegisteredAndFused) {
  const FaceSynthesizer synth(face_model());
  auto net = open_inference_network(kModel, NetworkPrecision::kFp32);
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
    EXPECT_EQ(r->trusted, 5u);
    const RigidTransform reference = seq->poses[0].transform();
    double worst = 0.0;
    for (std::size_t k = 1; k < seq->frames.size(); ++k) {
      const RigidTransform truth = reference * seq->poses[k].transform().inverse();
      const double deg =
          angle_between(truth.rotation, r->registration[k].transform.rotation) * 180.0 / 3.14159265358979323846;
      worst = std::max(worst, deg);
      EXPECT_LT(deg, kBurstFrameDeg) << "identity " << identity << " frame " << k;
    }
    std::printf("[ drnet    ] burst of identity %llu: worst frame %.3f deg, %zu points fused\n",
                static_cast<unsigned long long>(identity), worst, cloud.points.size());
    std::size_t total = 0;
    for (const SparseFrame& f : seq->frames) total += f.count;
    EXPECT_EQ(cloud.points.size(), total);  // every frame trusted, every point fused
  }
}

}  // namespace
}  // namespace sparseface
