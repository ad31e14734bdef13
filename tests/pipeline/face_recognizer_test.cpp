// The recognition stage around a network of the test's own (its output is
// a known function of the input map): verdicts, decisions against
// templates, size checks, and no allocation after start-up. The shipped
// FRNet's own numbers are tests/pipeline/frnet_model_test.cpp's.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "common/allocation_counter.h"
#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "pipeline/face_recognizer.h"
#include "synth/canonical_face.h"
#include "synth/recognition_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

// Output k = sum of the input pixels in row band k mod rows: depends on the
// map, so two faces give different embeddings; allocates nothing per run.
class BandNetwork final : public InferenceNetwork {
 public:
  BandNetwork(std::size_t inputs, std::size_t outputs) : inputs_(inputs), out_(outputs) {}
  Result<std::span<const float>> run(std::span<const float> input) override {
    if (input.size() != inputs_) return Error{ErrorCode::kInvalidArgument, "size"};
    std::fill(out_.begin(), out_.end(), 0.0f);
    for (std::size_t i = 0; i < input.size(); ++i) out_[(i * 7) % out_.size()] += input[i];
    return std::span<const float>(out_);
  }
  std::size_t input_size() const override { return inputs_; }
  std::size_t output_size() const override { return out_.size(); }

 private:
  std::size_t inputs_;
  std::vector<float> out_;
};

std::unique_ptr<InferenceNetwork> band_network(std::size_t inputs = 64 * 64, std::size_t outputs = kEmbeddingSize) {
  return std::make_unique<BandNetwork>(inputs, outputs);
}

std::vector<Eigen::Vector3f> face_cloud(std::uint64_t identity, double yaw) {
  const FaceSynthesizer synth(face_model());
  RecognitionEntry e;
  e.identity_seed = identity;
  e.base_pose.yaw = yaw;
  auto seq = make_recognition_sequence(synth, e);
  EXPECT_TRUE(seq.ok());
  return frame_points(seq->frames[0]);
}

Embedding unit(std::initializer_list<std::pair<std::size_t, float>> values) {
  Embedding e;
  for (auto [i, v] : values) e.values[i] = v;
  float n = 0.0f;
  for (float v : e.values) n += v * v;
  for (float& v : e.values) v /= std::sqrt(n);
  return e;
}

TEST(FaceRecognizer, EmbedsAFaceAsAUnitVectorAndRefusesAWall) {
  const FaceSynthesizer synth(face_model());
  auto r = FaceRecognizer::create(band_network(), canonical_face_points(synth));
  ASSERT_TRUE(r.ok()) << r.error().message;
  Embedding e;
  auto face = r->embed(face_cloud(150'001, 10.0), e);
  ASSERT_TRUE(face.ok()) << face.error().message;
  EXPECT_EQ(face->verdict, EmbedVerdict::kEmbedded);
  EXPECT_NEAR(FaceRecognizer::similarity(e, e), 1.0f, 1e-5f);
  EXPECT_GT(face->map.measured_pixels, 300u);

  std::vector<Eigen::Vector3f> wall;
  for (int i = -40; i <= 40; ++i) {
    for (int j = -40; j <= 40; ++j) wall.emplace_back(2.5f * i, 2.5f * j, 300.0f);
  }
  auto w = r->embed(wall, e);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->verdict, EmbedVerdict::kPoorFit);
}

TEST(FaceRecognizer, DecidesOnTheBestTemplate) {
  const FaceSynthesizer synth(face_model());
  FaceRecognizerOptions o;
  o.threshold = 0.9f;
  auto r = FaceRecognizer::create(band_network(), canonical_face_points(synth), o);
  ASSERT_TRUE(r.ok());
  const std::vector<Embedding> templates{unit({{0, 1.0f}}), unit({{1, 1.0f}, {2, 0.1f}}), unit({{3, 1.0f}})};
  const Decision near = r->decide(unit({{1, 1.0f}}), templates);
  EXPECT_TRUE(near.accept);
  EXPECT_EQ(near.best_template, 1u);
  EXPECT_NEAR(near.best_score, 1.0f / std::sqrt(1.01f), 1e-5f);
  // Halfway between two templates: the best is below the threshold.
  const Decision between = r->decide(unit({{0, 1.0f}, {3, 1.0f}}), templates);
  EXPECT_FALSE(between.accept);
  EXPECT_NEAR(between.best_score, std::sqrt(0.5f), 1e-5f);
  EXPECT_FALSE(r->decide(unit({{0, 1.0f}}), {}).accept);
}

TEST(FaceRecognizer, RefusesANetworkOfTheWrongShape) {
  const FaceSynthesizer synth(face_model());
  const auto face = canonical_face_points(synth);
  EXPECT_FALSE(FaceRecognizer::create(band_network(32 * 32), face).ok());
  EXPECT_FALSE(FaceRecognizer::create(band_network(64 * 64, 128), face).ok());
  EXPECT_FALSE(FaceRecognizer::create(nullptr, face).ok());
}

TEST(FaceRecognizer, AllocatesNothingAfterStartUp) {
  const FaceSynthesizer synth(face_model());
  auto r = FaceRecognizer::create(band_network(), canonical_face_points(synth));
  ASSERT_TRUE(r.ok());
  const auto a = face_cloud(150'002, -15.0), b = face_cloud(150'003, 20.0);
  std::vector<Embedding> templates(3);
  Embedding probe;
  ASSERT_TRUE(r->embed(a, templates[0]).ok());  // warm-up
  const std::size_t before = testing::heap_allocations();
  auto e = r->embed(b, probe);
  const Decision d = r->decide(probe, templates);
  const std::size_t after = testing::heap_allocations();
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(after, before);
  EXPECT_LE(d.best_score, 1.0f);
}

}  // namespace
}  // namespace sparseface
