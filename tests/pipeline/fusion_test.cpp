// Fusion and the paper's denoising against ground truth: a burst fused with
// its true transforms lies on the reference surface, and denoising pulls
// the noisy points back towards it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/test_model.h"
#include "geometry/kdtree.h"
#include "pipeline/fusion.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

// A flat 30 x 30 mm patch at z = 300 sampled every 1 mm, as one fused cloud.
FusedCloud flat_patch() {
  FusedCloud c;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) {
      c.points.emplace_back(static_cast<float>(x), static_cast<float>(y), 300.0f);
      c.frame.push_back(0);
      c.flags.push_back(0);
    }
  return c;
}

TEST(Denoise, PointFarOffTheSurfaceIsPulledToItsNeighboursMeanDepth) {
  FusedCloud c = flat_patch();
  const std::size_t far = 15 * 30 + 15, near = 5 * 30 + 5;
  c.points[far].z() = 305.0f;   // 5 mm off: more than the 2 mm tolerance
  c.points[near].z() = 301.5f;  // 1.5 mm off: within it
  Fuser fuser(1);
  fuser.denoise(c);
  EXPECT_NEAR(c.points[far].z(), 300.0f, 1e-4f);
  EXPECT_FLOAT_EQ(c.points[near].z(), 301.5f);
  EXPECT_EQ(c.denoised, 1u);
  // x and y never move.
  EXPECT_FLOAT_EQ(c.points[far].x(), 15.0f);
  EXPECT_FLOAT_EQ(c.points[far].y(), 15.0f);
}

TEST(Denoise, NeighbourhoodIsLateralWithinTheRadius) {
  FusedCloud c;
  for (float x : {0.0f, 2.9f, 6.0f}) {  // 2.9 mm is a neighbour of 0, 6 mm of neither
    c.points.emplace_back(x, 0.0f, 300.0f);
    c.frame.push_back(0);
    c.flags.push_back(0);
  }
  c.points[0].z() = 310.0f;  // 10 mm deeper: a 3-D radius would find no neighbour
  Fuser fuser(1);
  fuser.denoise(c);
  // Point 0's only lateral neighbour is point 1 (at 300): pulled to 300.
  EXPECT_NEAR(c.points[0].z(), 300.0f, 1e-4f);
  // Point 1's only neighbour was point 0 at 310 (mean computed before any
  // change): 10 mm off, so it moves to 310 — the rule, applied literally.
  EXPECT_NEAR(c.points[1].z(), 310.0f, 1e-4f);
  // Point 2 has no neighbour: kept.
  EXPECT_FLOAT_EQ(c.points[2].z(), 300.0f);
}

TEST(Denoise, ResultDoesNotDependOnPointOrder) {
  FusedCloud a = flat_patch();
  for (std::size_t i = 0; i < a.points.size(); i += 7) a.points[i].z() += static_cast<float>((i % 11)) - 5.0f;
  FusedCloud b = a;
  std::reverse(b.points.begin(), b.points.end());
  Fuser fuser(1);
  fuser.denoise(a);
  fuser.denoise(b);
  std::reverse(b.points.begin(), b.points.end());
  for (std::size_t i = 0; i < a.points.size(); ++i) EXPECT_FLOAT_EQ(a.points[i].z(), b.points[i].z()) << i;
}

TEST(Fuse, RejectsMismatchedInputs) {
  Fuser fuser(2);
  SparseFrame f{};
  const SparseFrame* frames[] = {&f, &f, &f};
  const RigidTransform transforms[3];
  FusedCloud out;
  EXPECT_FALSE(fuser.fuse(std::span(frames, 3), std::span(transforms, 2), out).ok());
  EXPECT_FALSE(fuser.fuse(std::span(frames, 3), std::span(transforms, 3), out).ok());  // over capacity
  f.count = kSparseFrameCapacity + 1;
  EXPECT_FALSE(fuser.fuse(std::span(frames, 1), std::span(transforms, 1), out).ok());
  EXPECT_TRUE(out.points.empty());
}

// Distances from fused points to the reference pose's dense (noise-free) scan.
struct SurfaceDistances {
  std::vector<double> noisy, clean;
};

SurfaceDistances distances(const KdTree& surface, const FusedCloud& c) {
  SurfaceDistances d;
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    if (c.flags[i] & kPointOccluder) continue;
    const double dist = std::sqrt(surface.nearest(c.points[i])->distance_sq);
    ((c.flags[i] & kPointNoisy) ? d.noisy : d.clean).push_back(dist);
  }
  return d;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

TEST(Fuse, TrueTransformsPutTheBurstOnTheReferenceSurfaceAndDenoisingHelps) {
  const FaceSynthesizer synth(face_model());
  for (std::uint64_t identity : {150000ull, 150001ull}) {
    const auto seq = make_protocol_sequence(synth, identity);
    ASSERT_TRUE(seq.ok()) << seq.error().message;
    const PreparedScan scan = synth.prepare(registration_scan_spec(synth, identity, 0));
    const DenseScan dense = synth.dense_scan(scan, seq->poses[0]);
    const KdTree surface(dense.points);

    std::vector<const SparseFrame*> frames;
    std::vector<RigidTransform> to_reference;
    const RigidTransform reference = seq->poses[0].transform();
    for (std::size_t k = 0; k < seq->frames.size(); ++k) {
      frames.push_back(&seq->frames[k]);
      to_reference.push_back(reference * seq->poses[k].transform().inverse());
    }
    FusionOptions raw_options;
    raw_options.denoise = false;
    Fuser raw_fuser(6, raw_options), fuser(6);
    FusedCloud raw, denoised;
    ASSERT_TRUE(raw_fuser.fuse(frames, to_reference, raw).ok());
    ASSERT_TRUE(fuser.fuse(frames, to_reference, denoised).ok());
    std::size_t total = 0;
    for (const SparseFrame* f : frames) total += f->count;
    EXPECT_EQ(raw.points.size(), total);
    EXPECT_GT(denoised.denoised, 0u);

    const SurfaceDistances before = distances(surface, raw), after = distances(surface, denoised);
    // Noise-free points of every frame land on the reference surface
    // (a face seen from another angle shows a little more or less of itself,
    // hence a mean, not a maximum).
    EXPECT_LT(mean(before.clean), 0.6) << identity;
    // Noisy points (sigma 2 mm along the ray) come much closer to it (the
    // distances before and after: bench/README.md, "Margins of the tests").
    EXPECT_GT(mean(before.noisy), 1.2) << identity;
    EXPECT_LT(mean(after.noisy), 0.7 * mean(before.noisy)) << identity;
    // And the clean ones are hardly disturbed.
    EXPECT_LT(mean(after.clean), mean(before.clean) + 0.1) << identity;
  }
}

TEST(Fuse, WrongTransformsDoNotLandOnTheSurface) {
  // The check above can fail: 5 degrees of error on every posed frame.
  const FaceSynthesizer synth(face_model());
  const auto seq = make_protocol_sequence(synth, 150000);
  ASSERT_TRUE(seq.ok());
  const DenseScan dense = synth.dense_scan(synth.prepare(registration_scan_spec(synth, 150000, 0)), seq->poses[0]);
  const KdTree surface(dense.points);
  std::vector<const SparseFrame*> frames;
  std::vector<RigidTransform> to_reference;
  const RigidTransform reference = seq->poses[0].transform();
  const RigidTransform error =
      RigidTransform::about_pivot(Quaternion::from_euler({5.0, 0.0, 0.0}), kPosePivot, Eigen::Vector3d::Zero());
  for (std::size_t k = 1; k < seq->frames.size(); ++k) {
    frames.push_back(&seq->frames[k]);
    to_reference.push_back(error * reference * seq->poses[k].transform().inverse());
  }
  FusionOptions o;
  o.denoise = false;
  Fuser fuser(6, o);
  FusedCloud c;
  ASSERT_TRUE(fuser.fuse(frames, to_reference, c).ok());
  EXPECT_GT(mean(distances(surface, c).clean), 1.0);
}

}  // namespace
}  // namespace sparseface
