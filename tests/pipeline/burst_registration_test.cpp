// A burst's failures, with the shipped DRNet (int8, as the device runs it)
// on protocol sequences of validation identities and the synthesiser's
// ground truth: a wrong frame count is an error, a frame the quality check
// does not trust is left out of the fused cloud (none of its points in it,
// every other frame's points where the true transform puts them), and a
// burst with too few trusted frames is rejected with that verdict and no
// cloud. (The accuracy of a good burst is drnet_model_test.cpp's.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <vector>

#include "common/test_model.h"
#include "geometry/kdtree.h"
#include "pipeline/burst_registration.h"
#include "pipeline/nn_inference_network.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

const std::filesystem::path kModel = std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models/drnet/drnet.sfnn";

// Validation identities (PROTOCOLS.md), never test seeds.
constexpr std::uint64_t kIdentity = 150100;

BurstRegistration make_burst(BurstOptions options = {}) {
  auto net = open_inference_network(kModel, NetworkPrecision::kInt8);
  EXPECT_TRUE(net.ok()) << net.error().message;
  auto burst = BurstRegistration::create(std::move(net).value(), options);
  EXPECT_TRUE(burst.ok()) << burst.error().message;
  return std::move(burst).value();
}

const SequenceRecord& sequence() {
  static const SequenceRecord seq = [] {
    const FaceSynthesizer synth(face_model());
    auto s = make_protocol_sequence(synth, kIdentity);
    EXPECT_TRUE(s.ok()) << s.error().message;
    return std::move(s).value();
  }();
  return seq;
}

// Frame k's true motion onto the reference (frame 0).
RigidTransform truth(const SequenceRecord& seq, std::size_t k) {
  return seq.poses[0].transform() * seq.poses[k].transform().inverse();
}

// Every point moved along z by up to +-20 mm: the points no longer lie on a
// face, so no transform puts more than a few percent of them within 1.5 mm
// of the reference surface. Resealed: a valid frame, just a bad view.
void corrupt(SparseFrame& f, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dz(-20.0f, 20.0f);
  for (std::uint32_t i = 0; i < f.count; ++i) f.xyz[i][2] += dz(rng);
  seal(f);
}

std::vector<SparseFrame> corrupted(std::initializer_list<std::size_t> bad) {
  std::vector<SparseFrame> frames = sequence().frames;
  for (std::size_t k : bad) corrupt(frames[k], static_cast<std::uint32_t>(k));
  return frames;
}

TEST(BurstRegistration, WrongFrameCountsAreErrorsAndLeaveNoCloud) {
  BurstRegistration burst = make_burst();
  const SequenceRecord& seq = sequence();
  ASSERT_EQ(seq.frames.size(), 6u);
  std::vector<SparseFrame> nine(kMaxBurstFrames + 1, seq.frames[0]);
  for (std::size_t k = 0; k < nine.size(); ++k) nine[k] = seq.frames[k % seq.frames.size()];
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, kMaxBurstFrames + 1}) {
    FusedCloud cloud;
    cloud.points.emplace_back(1.0f, 2.0f, 3.0f);  // left over from an earlier burst
    cloud.frame.push_back(0);
    cloud.flags.push_back(0);
    const auto r = burst.run(std::span<const SparseFrame>(nine.data(), n), cloud);
    ASSERT_FALSE(r.ok()) << n << " frames";
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument) << n << " frames";
    EXPECT_NE(r.error().message.find(std::to_string(n) + " frames"), std::string::npos) << r.error().message;
    EXPECT_TRUE(cloud.points.empty()) << n << " frames";
    EXPECT_TRUE(cloud.frame.empty()) << n << " frames";
  }
  // The limits themselves are bursts: 2 frames (one registration) and kMaxBurstFrames.
  BurstOptions one;
  one.min_trusted_frames = 1;
  BurstRegistration pair = make_burst(one);
  FusedCloud cloud;
  const auto two = pair.run(std::span<const SparseFrame>(seq.frames.data(), 2), cloud);
  ASSERT_TRUE(two.ok()) << two.error().message;
  EXPECT_EQ(two->frames, 2u);
  EXPECT_EQ(two->verdict, BurstVerdict::kFused);
  EXPECT_EQ(cloud.points.size(), std::size_t{seq.frames[0].count} + seq.frames[1].count);
  const auto eight = burst.run(std::span<const SparseFrame>(nine.data(), kMaxBurstFrames), cloud);
  ASSERT_TRUE(eight.ok()) << eight.error().message;
  EXPECT_EQ(eight->frames, kMaxBurstFrames);
  EXPECT_EQ(eight->trusted, kMaxBurstFrames - 1);
  EXPECT_EQ(eight->verdict, BurstVerdict::kFused);
}

TEST(BurstRegistration, EmptyFrameIsAnError) {
  BurstRegistration burst = make_burst();
  std::vector<SparseFrame> frames = sequence().frames;
  frames[2].count = 0;
  seal(frames[2]);
  FusedCloud cloud;
  const auto r = burst.run(frames, cloud);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("frame 2"), std::string::npos) << r.error().message;
  EXPECT_TRUE(cloud.points.empty());
}

// Frame 3 corrupted: registered, not trusted, and not fused. Denoising off,
// so that each fused point is exactly one input point moved by its frame's
// estimate, which the ground truth checks point by point.
TEST(BurstRegistration, UntrustedFrameIsLeftOutOfTheFusedCloud) {
  const SequenceRecord& seq = sequence();
  const std::vector<SparseFrame> frames = corrupted({3});
  BurstOptions options;
  options.fusion.denoise = false;
  BurstRegistration burst = make_burst(options);
  FusedCloud cloud;
  const auto r = burst.run(frames, cloud);
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("[ burst    ] frame 3 corrupted: scores");
  for (std::size_t k = 1; k < frames.size(); ++k) std::printf(" %.3f", r->registration[k].quality.score);
  std::printf("; %u of %u trusted, %zu points fused\n", r->trusted, r->frames - 1, cloud.points.size());
  EXPECT_EQ(r->verdict, BurstVerdict::kFused);
  EXPECT_EQ(r->frames, 6u);
  EXPECT_EQ(r->trusted, 4u);
  EXPECT_FALSE(r->used[3]);
  EXPECT_FALSE(r->registration[3].quality.trusted);
  // Trusted at 0.55; the corrupted frame scores far below.
  // Bounds about twice the measured (bench/README.md, "Margins of the tests").
  EXPECT_LT(r->registration[3].quality.score, 0.25);
  for (std::size_t k : {0u, 1u, 2u, 4u, 5u}) {
    EXPECT_TRUE(r->used[k]) << k;
    EXPECT_TRUE(r->registration[k].quality.trusted) << k;
  }

  // The cloud holds the five trusted frames' points, in burst order (the
  // cloud's frame label is the position among the fused frames), and so no
  // point of frame 3.
  std::size_t expected = 0;
  for (std::size_t k : {0u, 1u, 2u, 4u, 5u}) expected += frames[k].count;
  ASSERT_EQ(cloud.points.size(), expected);
  ASSERT_EQ(cloud.frame.size(), expected);
  std::size_t at = 0, label = 0;
  double worst = 0.0, sum = 0.0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (!r->used[k]) continue;
    const RigidTransform want = truth(seq, k);
    for (std::uint32_t i = 0; i < frames[k].count; ++i, ++at) {
      ASSERT_EQ(cloud.frame[at], label) << "frame " << k << " point " << i;
      const Eigen::Vector3d p(frames[k].xyz[i][0], frames[k].xyz[i][1], frames[k].xyz[i][2]);
      const double d = (cloud.points[at].cast<double>() - want.apply(p)).norm();
      worst = std::max(worst, d);
      sum += d;
    }
    ++label;
  }
  std::printf("[ burst    ] fused points against the true transforms: mean %.3f mm, worst %.3f mm\n",
              sum / static_cast<double>(expected), worst);
  // Bounds about twice the measured (bench/README.md, "Margins of the tests").
  EXPECT_LT(sum / static_cast<double>(expected), 0.25);
  EXPECT_LT(worst, 0.6);
}

// With denoising (the default), the cloud's size is still the trusted
// frames' and it lies on the reference surface; had frame 3 been fused, a
// sixth of it would be up to 20 mm off.
TEST(BurstRegistration, FusedCloudWithAnUntrustedFrameLiesOnTheReferenceSurface) {
  const SequenceRecord& seq = sequence();
  const std::vector<SparseFrame> frames = corrupted({3});
  BurstRegistration burst = make_burst();
  FusedCloud cloud;
  const auto r = burst.run(frames, cloud);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->verdict, BurstVerdict::kFused);
  std::size_t expected = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) expected += k == 3 ? 0 : frames[k].count;
  EXPECT_EQ(cloud.points.size(), expected);
  const FaceSynthesizer synth(face_model());
  const DenseScan dense = synth.dense_scan(synth.prepare(registration_scan_spec(synth, kIdentity, 0)), seq.poses[0]);
  const KdTree surface(dense.points);
  std::vector<double> d;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (cloud.flags[i] & kPointOccluder) continue;
    d.push_back(std::sqrt(surface.nearest(cloud.points[i])->distance_sq));
  }
  ASSERT_FALSE(d.empty());
  std::sort(d.begin(), d.end());
  double mean = 0.0;
  for (double x : d) mean += x;
  mean /= static_cast<double>(d.size());
  const double p99 = d[d.size() * 99 / 100];
  std::printf("[ burst    ] denoised cloud to the reference surface: mean %.3f mm, p99 %.3f mm\n", mean, p99);
  // Bounds about twice the measured (bench/README.md, "Margins of the tests").
  EXPECT_LT(mean, 0.75);
  EXPECT_LT(p99, 4.0);
}

TEST(BurstRegistration, TooFewTrustedFramesRejectTheBurst) {
  // Two of five corrupted: three trusted, the minimum (BurstOptions): fused.
  {
    BurstRegistration burst = make_burst();
    const std::vector<SparseFrame> frames = corrupted({2, 4});
    FusedCloud cloud;
    const auto r = burst.run(frames, cloud);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->trusted, 3u);
    EXPECT_EQ(r->verdict, BurstVerdict::kFused);
    EXPECT_FALSE(cloud.points.empty());
  }
  // Three of five: two trusted, one short: rejected, a result and not an
  // error, with no cloud (not even the reference's points).
  {
    BurstRegistration burst = make_burst();
    const std::vector<SparseFrame> frames = corrupted({1, 3, 5});
    FusedCloud cloud;
    cloud.points.emplace_back(1.0f, 2.0f, 3.0f);  // left over from an earlier burst
    cloud.frame.push_back(0);
    cloud.flags.push_back(0);
    const auto r = burst.run(frames, cloud);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->verdict, BurstVerdict::kTooFewTrusted);
    EXPECT_STREQ(to_string(r->verdict), "too few trusted registrations");
    EXPECT_EQ(r->frames, 6u);
    EXPECT_EQ(r->trusted, 2u);
    for (std::size_t k : {1u, 3u, 5u}) EXPECT_FALSE(r->registration[k].quality.trusted) << k;
    for (std::size_t k : {2u, 4u}) EXPECT_TRUE(r->registration[k].quality.trusted) << k;
    EXPECT_TRUE(cloud.points.empty());
    EXPECT_TRUE(cloud.frame.empty());
  }
  // A stricter burst: all five must be trusted, and one bad frame rejects it.
  {
    BurstOptions all;
    all.min_trusted_frames = 5;
    BurstRegistration burst = make_burst(all);
    FusedCloud cloud;
    const auto good = burst.run(sequence().frames, cloud);
    ASSERT_TRUE(good.ok());
    EXPECT_EQ(good->trusted, 5u);
    EXPECT_EQ(good->verdict, BurstVerdict::kFused);
    const auto bad = burst.run(corrupted({5}), cloud);
    ASSERT_TRUE(bad.ok());
    EXPECT_EQ(bad->trusted, 4u);
    EXPECT_EQ(bad->verdict, BurstVerdict::kTooFewTrusted);
    EXPECT_TRUE(cloud.points.empty());
  }
}

}  // namespace
}  // namespace sparseface
