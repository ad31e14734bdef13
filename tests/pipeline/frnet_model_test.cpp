// The FRNets on fused maps (models/frnet/frnet.sfnn, the unlock model, and
// frnet_F.sfnn, the Tables' F network) on the C++ runtime against PyTorch on
// real inputs: the canonical fused depth maps of validation scans and
// PyTorch's embeddings of them, written by train/export_frnet.py
// (<model>.check.in/.out). fp32 must reproduce PyTorch; int8 must stay within
// the model card's cosine. Then the whole stage on synthesised bursts: a
// person's own attempts score above other people.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "io/ply.h"
#include "pipeline/burst_registration.h"
#include "pipeline/face_recognizer.h"
#include "pipeline/nn_inference_network.h"
#include "synth/unlock_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

const std::filesystem::path kDir = std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models/frnet";

std::vector<float> read_floats(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  EXPECT_TRUE(f.good()) << path;
  f.seekg(0, std::ios::end);
  std::vector<float> v(static_cast<std::size_t>(f.tellg()) / sizeof(float));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
  return v;
}

double cosine(std::span<const float> a, std::span<const float> b) {
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += double(a[i]) * double(b[i]);
    aa += double(a[i]) * double(a[i]);
    bb += double(b[i]) * double(b[i]);
  }
  return ab / std::sqrt(aa * bb);
}

// The model card's int8 bound on real inputs.
constexpr double kMinInt8Cosine = 0.995;
constexpr float kMaxFp32Difference = 2e-4f;

class FrnetModel : public ::testing::TestWithParam<const char*> {};

TEST_P(FrnetModel, RuntimeReproducesPyTorchOnRealInputs) {
  const std::string stem = GetParam();
  const auto in = read_floats(kDir / (stem + ".check.in"));
  const auto out = read_floats(kDir / (stem + ".check.out"));
  ASSERT_FALSE(out.empty());
  const std::size_t count = out.size() / kEmbeddingSize;
  ASSERT_EQ(in.size() % count, 0u);
  const std::size_t plane = in.size() / count;
  for (NetworkPrecision p : {NetworkPrecision::kFp32, NetworkPrecision::kInt8}) {
    auto net = open_inference_network(kDir / (stem + ".sfnn"), p);
    ASSERT_TRUE(net.ok()) << net.error().message;
    ASSERT_EQ((*net)->input_size(), plane);
    for (std::size_t k = 0; k < count; ++k) {
      auto y = (*net)->run(std::span(in).subspan(k * plane, plane));
      ASSERT_TRUE(y.ok()) << y.error().message;
      const std::span<const float> want = std::span(out).subspan(k * kEmbeddingSize, kEmbeddingSize);
      if (p == NetworkPrecision::kFp32) {
        float worst = 0.0f;
        for (std::size_t i = 0; i < kEmbeddingSize; ++i) worst = std::max(worst, std::abs((*y)[i] - want[i]));
        EXPECT_LT(worst, kMaxFp32Difference) << "input " << k;
      } else {
        EXPECT_GT(cosine(*y, want), kMinInt8Cosine) << "input " << k;
      }
    }
  }
}

// Validation identities (PROTOCOLS.md), never test seeds.
constexpr std::uint64_t kFirstPerson = 199'000;
constexpr int kPeople = 3;

TEST_P(FrnetModel, APersonsAttemptsScoreAboveOtherPeople) {
  const std::string stem = GetParam();
  const FaceSynthesizer synth(face_model());
  auto face = read_ply_points(kDir / "canonical_face.ply");
  ASSERT_TRUE(face.ok()) << face.error().message;
  auto frnet = open_inference_network(kDir / (stem + ".sfnn"), NetworkPrecision::kInt8);
  ASSERT_TRUE(frnet.ok()) << frnet.error().message;
  auto rec = FaceRecognizer::create(std::move(frnet).value(), *face);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  auto drnet = open_inference_network(std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models/drnet/drnet.sfnn",
                                      NetworkPrecision::kInt8);
  ASSERT_TRUE(drnet.ok());
  auto burst = BurstRegistration::create(std::move(drnet).value());
  ASSERT_TRUE(burst.ok());
  FusedCloud cloud;
  const auto embed = [&](const RecognitionEntry& e) {
    Embedding out;
    auto seq = make_recognition_sequence(synth, e);
    EXPECT_TRUE(seq.ok());
    auto b = burst->run(seq->frames, cloud);
    EXPECT_TRUE(b.ok() && b->verdict == BurstVerdict::kFused);
    auto r = rec->embed(cloud.points, out);
    EXPECT_TRUE(r.ok() && r->verdict == EmbedVerdict::kEmbedded);
    return out;
  };
  std::vector<Embedding> enrolled, attempts;
  for (int p = 0; p < kPeople; ++p) {
    enrolled.push_back(embed(unlock_enrolment_entries(kFirstPerson + p)[0]));
    attempts.push_back(embed(unlock_attempt_entry(kFirstPerson + p, 0)));
  }
  for (int a = 0; a < kPeople; ++a) {
    const float own = FaceRecognizer::similarity(attempts[a], enrolled[a]);
    for (int p = 0; p < kPeople; ++p) {
      if (p == a) continue;
      EXPECT_GT(own, FaceRecognizer::similarity(attempts[a], enrolled[p])) << "attempt " << a << " person " << p;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, FrnetModel, ::testing::Values("frnet", "frnet_F"));

}  // namespace
}  // namespace sparseface
