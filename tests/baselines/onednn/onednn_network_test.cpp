// oneDNN's int8 executor (baselines/onednn) against our Int8Network on the
// same models, weights and scales: random ResNet-18s (nn/random_resnet.h,
// a regression head and an L2-normalised embedding) and the shipped DRNet.
// Same arithmetic, different rounding (oneDNN requantises in float, to
// nearest even; ours in fixed point, half away from zero), so the outputs
// must agree within a few of the output tensor's quanta, not bit for bit.
// This keeps issue 3's speed comparison honest: both sides compute the same
// network.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "baselines/onednn/onednn_network.h"
#include "baselines/onednn/onednn_threads.h"
#include "nn/int8_network.h"
#include "nn/model_file.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "nn/random_resnet.h"
#include "nn/nn_test_support.h"

namespace sparseface {
namespace {

const std::filesystem::path kDrnet = std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models/drnet/drnet.sfnn";

// Whether every oneDNN convolution runs on a dot-product (VNNI/AMX) kernel.
// Without one (AVX2, AVX-512 before VNNI, SSE4.1) oneDNN multiplies u8 by s8
// with vpmaddubsw, which adds pairs of products into int16 with saturation:
// two inputs above 128 against weights near +-127 overflow it, and the
// result is not the network's (oneDNN documents this and asks for 7-bit
// weights there). On an AVX2-only CPU the 6-channel stem, whose input uses
// the whole u8 range, then differs from ours by many quanta, but by at most 1
// with inputs kept at or below 128 (bench/README.md, "Against oneDNN called
// directly").
bool convolutions_use_dot_products(const OnednnNetwork& net) {
  for (const OnednnStep& s : net.steps()) {
    if (s.primitive.rfind("convolution", 0) != 0) continue;
    if (s.implementation.find("vnni") == std::string::npos && s.implementation.find("amx") == std::string::npos)
      return false;
  }
  return true;
}

// Uniform inputs over tensor 0's quantised range [0, q_max], so every input
// value is representable and none saturates.
std::vector<float> inputs_in_range(const nn::Model& m, std::size_t n, std::uint32_t seed, int q_max = 255) {
  const nn::TensorQuant& q = m.quant->tensors[0];
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(q.scale * static_cast<float>(-q.zero_point),
                                          q.scale * static_cast<float>(q_max - q.zero_point));
  std::vector<float> v(m.tensors[0].elements() * n);
  for (float& x : v) x = u(rng);
  return v;
}

nn::Model calibrated_resnet(const nn::ResNetSpec& spec) {
  nn::Model m = nn::resnet18(spec);
  const std::vector<float> calibration =
      nn::random_input(nn::TensorShape{m.tensors[0].c * 4, m.tensors[0].h, m.tensors[0].w}, 3);
  Result<nn::QuantParams> q = nn::calibrate(m, calibration, nn::CalibrationOptions{});
  EXPECT_TRUE(q) << q.error().message;
  m.quant = *q;
  return m;
}

struct Agreement {
  double max_quanta = 0.0;  // largest |ours - theirs| in steps of the output tensor's scale
  double cosine = 1.0;
};

Agreement compare(std::span<const float> ours, std::span<const float> theirs, float quantum) {
  Agreement a;
  double dot = 0, oo = 0, tt = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    a.max_quanta = std::max(a.max_quanta, std::abs(double{ours[i]} - double{theirs[i]}) / double{quantum});
    dot += double{ours[i]} * double{theirs[i]};
    oo += double{ours[i]} * double{ours[i]};
    tt += double{theirs[i]} * double{theirs[i]};
  }
  a.cosine = dot / std::sqrt(oo * tt);
  return a;
}

// Both executors (and fp32) on 3 inputs. Through a whole network the two
// int8 roundings drift apart as each drifts from fp32 (on these networks
// ours is 2-3.5 output quanta from fp32), so oneDNN must stay at cosine
// >= 0.999 to ours and within twice our own distance from fp32 (and 3
// quanta): as close to ours as int8 itself is to the real network.
void expect_agreement(const nn::Model& model, OnednnOptions options, std::uint32_t seed) {
  Result<nn::Int8Network> ours = nn::Int8Network::create(model);
  ASSERT_TRUE(ours) << ours.error().message;
  Result<OnednnNetwork> theirs = OnednnNetwork::create(model, options);
  Result<nn::Network> fp32 = nn::Network::create(model);
  ASSERT_TRUE(theirs) << theirs.error().message;
  ASSERT_EQ(theirs->output_count(), ours->output_count());
  const std::size_t per = model.tensors[0].elements();
  // Without dot-product kernels, oneDNN's own int16 saturation (above) is
  // kept out of the comparison by inputs at or below 127.
  const bool exact_products = convolutions_use_dot_products(*theirs);
  const std::vector<float> inputs = inputs_in_range(model, 3, seed, exact_products ? 255 : 127);
  if (!exact_products) std::printf("oneDNN runs int8 convolutions without VNNI here: inputs kept at or below 127\n");
  for (std::size_t k = 0; k < 3; ++k) {
    const std::span<const float> input = std::span(inputs).subspan(k * per, per);
    ASSERT_TRUE(ours->run(input));
    ASSERT_TRUE(theirs->run(input));
    ASSERT_TRUE(fp32->run(input));
    for (std::size_t o = 0; o < ours->output_count(); ++o) {
      const float quantum = model.quant->tensors[model.outputs[o]].scale;
      const Agreement a = compare(ours->output(o), theirs->output(o), quantum);
      const Agreement f = compare(ours->output(o), fp32->output(o), quantum);
      EXPECT_LE(a.max_quanta, std::max(3.0, 2.0 * f.max_quanta)) << "input " << k << " output " << o;
      EXPECT_GE(a.cosine, 0.999) << "input " << k << " output " << o;
      std::printf(
          "input %zu output %zu: |ours - oneDNN| up to %.2f quanta, cosine %.6f; |ours - fp32| up to %.2f, "
          "cosine %.6f\n",
          k, o, a.max_quanta, a.cosine, f.max_quanta, f.cosine);
    }
  }
}

// Layer i alone as a model (its input tensor 0, its output tensor 1), with
// the same weights and quantisation.
nn::Model single_layer(const nn::Model& m, std::size_t i) {
  const nn::Layer& l = m.layers[i];
  nn::Model s;
  s.tensors = {m.tensors[l.inputs[0]], m.tensors[l.output]};
  nn::Layer copy = l;
  copy.inputs = {0};
  copy.output = 1;
  s.layers = {copy};
  s.outputs = {1};
  s.weights = m.weights;
  s.quant = nn::QuantParams{{m.quant->tensors[l.inputs[0]], m.quant->tensors[l.output]}, {m.quant->weight_scales[i]}};
  return s;
}

// Every layer but the adds on its own, fed the tensor our runtime computed
// for it (dequantised; oneDNN quantises it back to the same bytes): the two
// then differ only in how they round the requantised value, by at most 1
// quantum and rarely. Without dot-product kernels oneDNN's int16 pair
// saturation also shows on the few outputs where two inputs above 128 meet
// large weights (how many on the shipped DRNet: bench/README.md, "Margins of
// the tests"); those may exceed 1 quantum, on at most 0.5% of the values.
void expect_each_layer_agrees(const nn::Model& model, std::uint32_t seed) {
  Result<nn::Int8Network> whole = nn::Int8Network::create(model, nn::NetworkOptions{.keep_every_tensor = true});
  ASSERT_TRUE(whole) << whole.error().message;
  Result<OnednnNetwork> probe = OnednnNetwork::create(model);
  ASSERT_TRUE(probe) << probe.error().message;
  const bool exact_products = convolutions_use_dot_products(*probe);
  ASSERT_TRUE(whole->run(inputs_in_range(model, 1, seed, exact_products ? 255 : 127)));
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    const nn::Layer& l = model.layers[i];
    if (l.kind == nn::LayerKind::kAdd) continue;
    const nn::Model one = single_layer(model, i);
    const nn::TensorShape& in = one.tensors[0];
    const std::size_t pixels = std::size_t{in.h} * in.w;
    std::vector<float> hwc(in.elements()), planar(in.elements());
    whole->dequantize_tensor(l.inputs[0], hwc);
    for (std::size_t p = 0; p < pixels; ++p)
      for (std::size_t c = 0; c < in.c; ++c) planar[c * pixels + p] = hwc[p * in.c + c];
    Result<nn::Int8Network> ours = nn::Int8Network::create(one);
    Result<OnednnNetwork> theirs = OnednnNetwork::create(one);
    ASSERT_TRUE(ours && theirs) << "layer " << i;
    ASSERT_TRUE(ours->run(planar) && theirs->run(planar));
    const float quantum = one.quant->tensors[1].scale;
    std::size_t differing = 0, beyond_one = 0;
    double worst = 0.0;
    for (std::size_t k = 0; k < ours->output(0).size(); ++k) {
      const double d = std::abs(double{ours->output(0)[k]} - double{theirs->output(0)[k]}) / double{quantum};
      worst = std::max(worst, d);
      if (d > 0.5) ++differing;
      if (d > 1.001) ++beyond_one;
    }
    const auto n = static_cast<double>(ours->output(0).size());
    const std::string what = "layer " + std::to_string(i) + " (" + nn::to_string(l.kind) + ")";
    EXPECT_LE(static_cast<double>(differing) / n, 0.01) << what;
    if (exact_products)
      EXPECT_EQ(beyond_one, 0u) << what << ": up to " << worst << " quanta";
    else
      EXPECT_LE(static_cast<double>(beyond_one) / n, 0.005) << what << ": up to " << worst << " quanta";
    std::printf("%s: %.3f%% of values differ, by up to %.0f quanta\n", what.c_str(), 100.0 * differing / n, worst);
  }
}

const nn::ResNetSpec kHead{"resnet18_half_6x64", 6, 32, 64, 512, 7, false};
const nn::ResNetSpec kEmbedding{"resnet18_half_1x64_l2", 1, 32, 64, 512, 7, true};

TEST(OnednnNetwork, MatchesInt8NetworkOnRandomResNetWithHead) { expect_agreement(calibrated_resnet(kHead), {}, 11); }

TEST(OnednnNetwork, MatchesInt8NetworkOnRandomResNetWithEmbedding) {
  expect_agreement(calibrated_resnet(kEmbedding), {}, 12);
}

TEST(OnednnNetwork, MatchesInt8NetworkWithBinaryAdds) {
  expect_agreement(calibrated_resnet(kHead), OnednnOptions{.fuse_residual_add = false}, 13);
}

TEST(OnednnNetwork, EveryLayerAloneMatchesInt8NetworkOnRandomResNets) {
  expect_each_layer_agrees(calibrated_resnet(kHead), 21);
  expect_each_layer_agrees(calibrated_resnet(kEmbedding), 22);
}

TEST(OnednnNetwork, EveryLayerAloneMatchesInt8NetworkOnShippedDrnet) {
  Result<nn::Model> m = nn::read_model(kDrnet);
  ASSERT_TRUE(m) << m.error().message;
  expect_each_layer_agrees(*m, 23);
}

TEST(OnednnNetwork, MatchesInt8NetworkOnShippedDrnet) {
  Result<nn::Model> m = nn::read_model(kDrnet);
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_TRUE(m->quant.has_value());
  expect_agreement(*m, {}, 14);
}

// tests/nn's every-layer graph (odd sizes, a stride-2 conv on 3 channels,
// asymmetric pooling padding, an int8 fc with a zero point, L2) with its
// average pooling made a max pooling (which oneDNN's mapping refuses, as our
// runtime does), and the residual add's output as a second, u8 output. The
// add cannot be fused (its convolution reads the residual itself), so it
// runs as a binary add.
nn::Model every_layer_model_without_avg_pool() {
  nn::Model m = nn::test::every_layer_model();
  for (nn::Layer& l : m.layers)
    if (l.kind == nn::LayerKind::kAvgPool) l.kind = nn::LayerKind::kMaxPool;
  m.outputs = {10, 4};
  std::vector<float> calibration;
  for (std::uint32_t k = 0; k < 8; ++k) {
    const std::vector<float> one = nn::random_input(m.tensors[0], 30 + k);
    calibration.insert(calibration.end(), one.begin(), one.end());
  }
  Result<nn::QuantParams> q = nn::calibrate(m, calibration, nn::CalibrationOptions{});
  EXPECT_TRUE(q) << q.error().message;
  m.quant = *q;
  return m;
}

TEST(OnednnNetwork, MatchesInt8NetworkOnEveryLayerKindAndSeveralOutputs) {
  const nn::Model m = every_layer_model_without_avg_pool();
  expect_agreement(m, {}, 15);
  expect_each_layer_agrees(m, 16);
  Result<OnednnNetwork> net = OnednnNetwork::create(m);
  ASSERT_TRUE(net) << net.error().message;
  EXPECT_TRUE(std::any_of(net->steps().begin(), net->steps().end(),
                          [](const OnednnStep& s) { return s.primitive == "binary add"; }));
}

TEST(OnednnNetwork, RefusesWindowedAveragePooling) {
  nn::Model m = nn::test::every_layer_model();
  Result<nn::QuantParams> q = nn::calibrate(m, nn::random_input(m.tensors[0], 40), nn::CalibrationOptions{});
  ASSERT_TRUE(q) << q.error().message;
  m.quant = *q;
  Result<OnednnNetwork> net = OnednnNetwork::create(m);
  ASSERT_FALSE(net);
  EXPECT_EQ(net.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(net.error().message.find("average pooling"), std::string::npos) << net.error().message;
}

// Every residual add of a ResNet-18 becomes its convolution's sum post-op,
// and oneDNN runs no convolution on its reference (non-jit) kernels.
TEST(OnednnNetwork, FusesEveryResidualAddIntoJitConvolutions) {
  const nn::Model m = calibrated_resnet(kHead);
  Result<OnednnNetwork> net = OnednnNetwork::create(m);
  ASSERT_TRUE(net) << net.error().message;
  const auto adds =
      std::count_if(m.layers.begin(), m.layers.end(), [](const nn::Layer& l) { return l.kind == nn::LayerKind::kAdd; });
  std::size_t fused = 0;
  for (const OnednnStep& s : net->steps()) {
    if (s.primitive == "convolution+sum") ++fused;
    if (s.primitive.rfind("convolution", 0) == 0) {
      EXPECT_NE(s.implementation.rfind("ref", 0), 0u) << "layer " << s.layers[0] << ": " << s.implementation;
    }
    EXPECT_NE(s.primitive, "binary add");
  }
  EXPECT_EQ(fused, static_cast<std::size_t>(adds));
}

// One OpenMP thread: the calling thread, no pool started.
TEST(OnednnNetwork, RunsOnTheCallingThreadOnly) {
  const std::size_t before = process_thread_count();
  ASSERT_GT(before, 0u);
  const nn::Model m = calibrated_resnet(kHead);
  Result<OnednnNetwork> net = OnednnNetwork::create(m);
  ASSERT_TRUE(net) << net.error().message;
  const std::vector<float> input = inputs_in_range(m, 1, 5);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(net->run(input));
  EXPECT_EQ(onednn_max_threads(), 1);
  EXPECT_EQ(process_thread_count(), before);
}

TEST(OnednnNetwork, RefusesModelsWithoutInt8SectionAndWrongInputs) {
  nn::Model m = nn::resnet18(kHead);
  Result<OnednnNetwork> none = OnednnNetwork::create(m);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kInvalidArgument);
  Result<OnednnNetwork> net = OnednnNetwork::create(calibrated_resnet(kHead));
  ASSERT_TRUE(net) << net.error().message;
  const std::vector<float> short_input(10, 0.0f);
  EXPECT_FALSE(net->run(short_input));
  EXPECT_FALSE(onednn_version().empty());
}

}  // namespace
}  // namespace sparseface
