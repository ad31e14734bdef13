// DRNet registration's plumbing, with a network stand-in that sees the real
// input and answers from ground truth: the maps it is given are the
// synthesiser's, and its answer, read back as a transform in camera
// coordinates, moves the source onto the target. (The trained network's own
// accuracy is measured by `sparseface eval registration` and tested in
// drnet_model_test.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "pipeline/drnet_registration.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

// Answers each pass with a fixed list of outputs and keeps the inputs.
class ScriptedNetwork : public InferenceNetwork {
 public:
  ScriptedNetwork(std::size_t input_size, std::vector<std::vector<float>> answers)
      : input_size_(input_size), answers_(std::move(answers)) {}
  Result<std::span<const float>> run(std::span<const float> input) override {
    inputs.emplace_back(input.begin(), input.end());
    const auto& a = answers_[std::min(inputs.size() - 1, answers_.size() - 1)];
    return std::span<const float>(a);
  }
  std::size_t input_size() const override { return input_size_; }
  std::size_t output_size() const override { return 7; }
  std::vector<std::vector<float>> inputs;

 private:
  std::size_t input_size_;
  std::vector<std::vector<float>> answers_;
};

std::vector<float> truth_output(const RigidTransform& truth_about_c) {
  const Quaternion& q = truth_about_c.rotation;
  const Eigen::Vector3d& t = truth_about_c.translation;
  return {static_cast<float>(q.w),   static_cast<float>(q.x),   static_cast<float>(q.y),  static_cast<float>(q.z),
          static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())};
}

constexpr int kSize = 64;
constexpr std::size_t kPlane = kSize * kSize;

TEST(DrnetRegistration, FeedsTheProtocolMapsAndReadsTheTransformAboutTheCentroid) {
  const FaceSynthesizer synth(face_model());
  const auto pair = make_registration_pair(synth, RegistrationSet::kDifficult, 150010);
  ASSERT_TRUE(pair.ok());
  auto net = std::make_unique<ScriptedNetwork>(6 * kPlane, std::vector<std::vector<float>>{truth_output(pair->truth)});
  ScriptedNetwork* seen = net.get();
  DrnetOptions options;
  options.passes = 1;
  auto reg = DrnetRegistration::create(std::move(net), options);
  ASSERT_TRUE(reg.ok()) << reg.error().message;
  ASSERT_TRUE(reg->set_target(pair->target).ok());
  EXPECT_LT((reg->target_centroid() - pair->centroid).norm(), 1e-6);
  const auto estimate = reg->register_source(pair->source);
  ASSERT_TRUE(estimate.ok()) << estimate.error().message;

  // The input: source planes then target planes, maps about c, as training saw them.
  MapGeometry g;
  g.width = g.height = kSize;
  g.pixel_mm = 200.0f / kSize;
  g.center = pair->centroid.cast<float>();
  const CoordinateMap src = make_coordinate_map(frame_points(pair->source), g);
  const CoordinateMap dst = make_coordinate_map(frame_points(pair->target), g);
  ASSERT_EQ(seen->inputs.size(), 1u);
  const std::vector<float>& in = seen->inputs[0];
  // All six planes, in order (x, y, z of the source, then of the target), each
  // byte for byte, and each holding part of the face (a plane left empty or
  // two planes swapped would not pass).
  ASSERT_EQ(in.size(), 6 * kPlane);
  const std::vector<float>* planes[6] = {&src.x, &src.y, &src.z, &dst.x, &dst.y, &dst.z};
  for (std::size_t k = 0; k < 6; ++k) {
    ASSERT_EQ(planes[k]->size(), kPlane) << "plane " << k;
    EXPECT_EQ(std::memcmp(in.data() + k * kPlane, planes[k]->data(), kPlane * 4), 0) << "plane " << k;
    std::size_t filled = 0;
    for (float v : *planes[k]) filled += v != 0.0f;
    EXPECT_GT(filled, kPlane / 8) << "plane " << k;
  }
  EXPECT_NE(std::memcmp(src.x.data(), src.y.data(), kPlane * 4), 0);
  EXPECT_NE(std::memcmp(src.z.data(), dst.z.data(), kPlane * 4), 0);

  // The answer, as a camera-frame transform, maps source points onto where
  // the truth puts them.
  const Eigen::Matrix3d r = pair->truth.rotation.matrix();
  for (std::uint32_t i = 0; i < pair->source.count; i += 97) {
    const Eigen::Vector3d x(pair->source.xyz[i][0], pair->source.xyz[i][1], pair->source.xyz[i][2]);
    const Eigen::Vector3d want = r * (x - pair->centroid) + pair->truth.translation + pair->centroid;
    EXPECT_LT((estimate->transform.apply(x) - want).norm(), 1e-3) << i;
  }
  EXPECT_EQ(estimate->passes, 1);
}

TEST(DrnetRegistration, SecondPassSeesTheMovedSourceAndComposes) {
  const FaceSynthesizer synth(face_model());
  const auto pair = make_registration_pair(synth, RegistrationSet::kStandard, 150011);
  ASSERT_TRUE(pair.ok());
  // Pass 1 answers the truth; pass 2 then sees a source already on the
  // target and answers identity: the composition stays the truth.
  const std::vector<float> identity = {1, 0, 0, 0, 0, 0, 0};
  auto net = std::make_unique<ScriptedNetwork>(6 * kPlane,
                                               std::vector<std::vector<float>>{truth_output(pair->truth), identity});
  ScriptedNetwork* seen = net.get();
  auto reg = DrnetRegistration::create(std::move(net));
  ASSERT_TRUE(reg.ok());
  ASSERT_TRUE(reg->set_target(pair->target).ok());
  const auto estimate = reg->register_source(pair->source);
  ASSERT_TRUE(estimate.ok());
  EXPECT_EQ(estimate->passes, 2);
  ASSERT_EQ(seen->inputs.size(), 2u);
  // The second pass's source planes are the moved source: its z plane is
  // now close to the target's wherever both are valid.
  const std::vector<float>& in = seen->inputs[1];
  double before = 0.0, after = 0.0;
  int n = 0;
  for (std::size_t p = 0; p < kPlane; ++p) {
    if (in[2 * kPlane + p] == 0.0f || in[5 * kPlane + p] == 0.0f || seen->inputs[0][2 * kPlane + p] == 0.0f) continue;
    before += std::abs(static_cast<double>(seen->inputs[0][2 * kPlane + p] - in[5 * kPlane + p]));
    after += std::abs(static_cast<double>(in[2 * kPlane + p] - in[5 * kPlane + p]));
    ++n;
  }
  ASSERT_GT(n, 200);
  EXPECT_LT(after / n, 1.5);
  EXPECT_GT(before / n, 2.0 * after / n);
  const double angle = angle_between(estimate->transform.rotation, pair->truth.rotation);
  EXPECT_LT(angle, 1e-4);
}

TEST(DrnetRegistration, RejectsMismatchedNetworksAndEmptyFrames) {
  EXPECT_FALSE(DrnetRegistration::create(nullptr).ok());
  EXPECT_FALSE(
      DrnetRegistration::create(std::make_unique<ScriptedNetwork>(5 * kPlane, std::vector<std::vector<float>>{{1}}))
          .ok());
  auto reg = DrnetRegistration::create(
      std::make_unique<ScriptedNetwork>(6 * kPlane, std::vector<std::vector<float>>{{1, 0, 0, 0, 0, 0, 0}}));
  ASSERT_TRUE(reg.ok());
  SparseFrame empty{};
  EXPECT_FALSE(reg->register_source(empty).ok());  // no target yet
  EXPECT_FALSE(reg->set_target(empty).ok());
}

TEST(DrnetRegistration, NonFiniteOutputIsAnError) {
  const FaceSynthesizer synth(face_model());
  const auto pair = make_registration_pair(synth, RegistrationSet::kStandard, 150012);
  ASSERT_TRUE(pair.ok());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto reg = DrnetRegistration::create(
      std::make_unique<ScriptedNetwork>(6 * kPlane, std::vector<std::vector<float>>{{1, 0, 0, 0, nan, 0, 0}}));
  ASSERT_TRUE(reg.ok());
  ASSERT_TRUE(reg->set_target(pair->target).ok());
  const auto estimate = reg->register_source(pair->source);
  ASSERT_FALSE(estimate.ok());
  EXPECT_EQ(estimate.error().code, ErrorCode::kCorrupt);
}

}  // namespace
}  // namespace sparseface
