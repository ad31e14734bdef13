// Identities, expressions and occluders change the surface by much more
// than sampling noise; the same seed always gives the same data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "geometry/kdtree.h"
#include "synth/recognition_sets.h"
#include "synth/registration_sets.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

using testing::face_model;

// Median distance from the noise-free points of `frame` to `surface`.
double median_distance(const SparseFrame& frame, const DenseScan& surface) {
  const KdTree tree(surface.points);
  std::vector<double> d;
  for (std::uint32_t i = 0; i < frame.count; ++i) {
    if (frame.point_flags[i] & kPointNoisy) continue;
    const Eigen::Vector3f p(frame.xyz[i][0], frame.xyz[i][1], frame.xyz[i][2]);
    d.push_back(std::sqrt(tree.nearest(p)->distance_sq));
  }
  std::sort(d.begin(), d.end());
  return d[d.size() / 2];
}

TEST(Identity, TwoIdentitiesDifferByMuchMoreThanSamplingNoise) {
  const FaceSynthesizer synth(face_model());
  for (std::uint64_t s = 0; s < 4; ++s) {
    const std::uint64_t a = 1'000'000 + 2 * s, b = a + 1;
    ScanSpec spec_a, spec_b;
    spec_a.identity_seed = a;
    spec_b.identity_seed = b;
    const DenseScan dense_a = synth.dense_scan(synth.prepare(spec_a), HeadPose{});
    const DenseScan dense_b = synth.dense_scan(synth.prepare(spec_b), HeadPose{});
    SparseFrame frame{};
    ASSERT_TRUE(synth.sparse_frame(dense_a, a, 0, 0, frame).ok());
    const double same = median_distance(frame, dense_a);
    const double other = median_distance(frame, dense_b);
    EXPECT_LT(same, 0.05) << "noise-free sparse points lie on their own surface";
    EXPECT_GT(other, 1.0) << "identities " << a << " and " << b;
    EXPECT_GT(other, 10 * same + 0.5);
  }
}

TEST(Identity, SameSeedGivesIdenticalFrames) {
  const FaceSynthesizer synth(face_model());
  const auto a = make_registration_pair(synth, RegistrationSet::kDifficult, 1'010'123);
  const auto b = make_registration_pair(synth, RegistrationSet::kDifficult, 1'010'123);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->source.count, b->source.count);
  EXPECT_EQ(std::memcmp(a->source.xyz, b->source.xyz, sizeof(float) * 3 * a->source.count), 0);
  EXPECT_EQ(a->source.checksum, b->source.checksum);
  EXPECT_EQ(a->target.checksum, b->target.checksum);
}

TEST(Expressions, ProtocolHas33ModesAndDrawsOneToThree) {
  const FaceModel& model = face_model();
  const auto modes = protocol_expression_modes(model);
  ASSERT_EQ(modes.size(), 33u);
  EXPECT_EQ(modes[0].name, "browDown");
  EXPECT_EQ(modes[0].shapes.size(), 2u);
  for (std::uint64_t s = 0; s < 50; ++s) {
    const ExpressionWeights w = draw_registration_expression(model, modes, 1'000'000 + s, 0);
    std::size_t active_modes = 0;
    for (const auto& m : modes) {
      const float v = w[m.shapes[0]];
      for (std::uint32_t shape : m.shapes) EXPECT_EQ(w[shape], v) << "pairs move together";
      if (v != 0.0f) {
        ++active_modes;
        EXPECT_GE(v, 0.2f);
        EXPECT_LE(v, 0.8f);
      }
    }
    EXPECT_GE(active_modes, 1u);
    EXPECT_LE(active_modes, 3u);
  }
}

TEST(Expressions, NamedExpressionsMoveTheFace) {
  const FaceModel& model = face_model();
  const auto identity = identity_weights(5);
  const FaceShape neutral = build_face(model, identity, named_expression(model, NamedExpression::kNeutral, 1.0));
  for (std::size_t e = 1; e < static_cast<std::size_t>(NamedExpression::kCount); ++e) {
    const auto named = static_cast<NamedExpression>(e);
    const FaceShape face = build_face(model, identity, named_expression(model, named, 1.0));
    double max_move = 0;
    for (std::uint32_t v = model.face.begin; v < model.face.end; ++v) {
      max_move = std::max(max_move, static_cast<double>((face.vertices[v] - neutral.vertices[v]).norm()));
    }
    EXPECT_GT(max_move, 2.0) << to_string(named);
    EXPECT_EQ(face.placement_nose_tip, neutral.placement_nose_tip) << "placement ignores expressions";
  }
}

TEST(Occluders, EveryKindHidesPartOfTheFaceFromTheSensor) {
  const FaceSynthesizer synth(face_model());
  ScanSpec plain;
  plain.identity_seed = 2'000'001;
  const DenseScan face_only = synth.dense_scan(synth.prepare(plain), HeadPose{});
  for (std::size_t k = 1; k < static_cast<std::size_t>(OccluderKind::kCount); ++k) {
    ScanSpec spec = plain;
    spec.occluder = static_cast<OccluderKind>(k);
    const DenseScan scan = synth.dense_scan(synth.prepare(spec), HeadPose{});
    const auto occluder_points = std::count(scan.surface.begin(), scan.surface.end(), Surface::kOccluder);
    const auto face_points = static_cast<std::ptrdiff_t>(scan.size()) - occluder_points;
    EXPECT_GT(occluder_points, 300) << to_string(spec.occluder);
    EXPECT_LT(face_points, static_cast<std::ptrdiff_t>(face_only.size()) - 300)
        << to_string(spec.occluder) << " should hide face pixels";
  }
}

TEST(RecognitionSets, CountsFollowTheProtocolTable) {
  const auto b = make_recognition_set("B"), c = make_recognition_set("C"), u = make_recognition_set("U");
  ASSERT_TRUE(b && c && u);
  EXPECT_EQ(b->gallery.size(), 105u);
  EXPECT_EQ(b->probes.size(), 2795u);
  EXPECT_EQ(c->gallery.size(), 123u);
  EXPECT_EQ(c->probes.size(), 3432u);
  EXPECT_EQ(u->identities, 143u);
  EXPECT_EQ(u->gallery.size(), 122u);
  EXPECT_EQ(u->probes.size(), 627u);
  for (const auto* set : {&*b, &*c, &*u}) {
    for (const auto& e : set->gallery) EXPECT_EQ(e.scan, 0u);
    for (const auto& e : set->probes) EXPECT_GT(e.scan, 0u);
  }
  EXPECT_EQ(u->probes.back().identity_seed, 2'200'142u);
}

}  // namespace
}  // namespace sparseface
