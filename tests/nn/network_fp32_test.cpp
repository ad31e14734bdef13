// The fp32 executor against PyTorch on exported networks, against itself
// with and without a shared arena, and on a hand-made graph with every
// layer kind against a direct implementation of the layer definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nn/model_file.h"
#include "nn/network.h"
#include "nn_test_support.h"
#include "torch_fixtures.h"

namespace sparseface::nn {
namespace {

// Tolerance against PyTorch: |ours - torch| <= 1e-4 * max|torch| per
// element (summation order and fused multiply-adds differ, nothing else).
void expect_close_to_torch(std::span<const float> ours, const std::vector<float>& torch) {
  ASSERT_EQ(ours.size(), torch.size());
  float peak = 0.0f, worst = 0.0f;
  for (float v : torch) peak = std::max(peak, std::abs(v));
  for (std::size_t i = 0; i < torch.size(); ++i) worst = std::max(worst, std::abs(ours[i] - torch[i]));
  EXPECT_LE(worst, 1e-4f * peak) << "max abs error " << worst << " of max |output| " << peak;
  EXPECT_GT(peak, 0.0f);
  ::testing::Test::RecordProperty("max_abs_error", std::to_string(worst));
  ::testing::Test::RecordProperty("max_abs_output", std::to_string(peak));
}

TEST(NetworkFp32, DrnetMatchesPytorch) {
  const test::TorchFixture& f = test::torch_fixture("drnet");
  Result<Network> net = Network::open(f.model);
  ASSERT_TRUE(net) << net.error().message;
  EXPECT_EQ(net->input_shape(), (TensorShape{6, 64, 64}));
  Result<std::span<const float>> out = net->run(test::read_floats(f.input));
  ASSERT_TRUE(out) << out.error().message;
  expect_close_to_torch(*out, test::read_floats(f.expected));
}

TEST(NetworkFp32, FrnetEmbeddingMatchesPytorch) {
  const test::TorchFixture& f = test::torch_fixture("frnet");
  Result<Network> net = Network::open(f.model);
  ASSERT_TRUE(net) << net.error().message;
  Result<std::span<const float>> out = net->run(test::read_floats(f.input));
  ASSERT_TRUE(out) << out.error().message;
  ASSERT_EQ(out->size(), 512u);
  double norm = 0.0;
  for (float v : *out) norm += double{v} * double{v};
  EXPECT_NEAR(std::sqrt(norm), 1.0, 1e-5);
  expect_close_to_torch(*out, test::read_floats(f.expected));
}

TEST(NetworkFp32, SharedArenaGivesTheSameOutputAndIsSmaller) {
  const test::TorchFixture& f = test::torch_fixture("drnet");
  Result<Network> shared = Network::open(f.model);
  Result<Network> separate = Network::open(f.model, NetworkOptions{.keep_every_tensor = true});
  ASSERT_TRUE(shared && separate);
  const std::vector<float> input = test::read_floats(f.input);
  const std::vector<float> a((*shared->run(input)).begin(), (*shared->run(input)).end());
  const std::vector<float> b((*separate->run(input)).begin(), (*separate->run(input)).end());
  EXPECT_EQ(a, b);
  EXPECT_LT(shared->arena_bytes() * 2, separate->arena_bytes());
}

TEST(NetworkFp32, WrongInputSizeIsAnError) {
  Result<Network> net = Network::create(test::every_layer_model());
  ASSERT_TRUE(net);
  std::vector<float> input(10);
  Result<std::span<const float>> out = net->run(input);
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().code, ErrorCode::kInvalidArgument);
}

// Direct definitions on planar C x H x W tensors, in double, for the
// hand-made graph: an implementation that shares no code with the runtime.
std::vector<double> reference_run(const Model& m, const std::vector<float>& input) {
  std::vector<std::vector<double>> t(m.tensors.size());
  t[0].assign(input.begin(), input.end());
  auto at = [&](std::size_t i, std::size_t c, long y, long x) {
    const TensorShape s = m.tensors[i];
    return t[i][(c * s.h + static_cast<std::size_t>(y)) * s.w + static_cast<std::size_t>(x)];
  };
  for (const Layer& l : m.layers) {
    const TensorShape in = m.tensors[l.inputs[0]], out = m.tensors[l.output];
    std::vector<double>& y = t[l.output];
    y.assign(out.elements(), 0.0);
    const Window& w = l.window;
    for (std::size_t c = 0; c < out.c; ++c)
      for (std::size_t oy = 0; oy < out.h; ++oy)
        for (std::size_t ox = 0; ox < out.w; ++ox) {
          double v = 0.0;
          const long y0 = static_cast<long>(oy * w.stride_h) - w.pad_top,
                     x0 = static_cast<long>(ox * w.stride_w) - w.pad_left;
          auto inside = [&](long iy, long ix) { return iy >= 0 && ix >= 0 && iy < long(in.h) && ix < long(in.w); };
          switch (l.kind) {
            case LayerKind::kConv2d:
            case LayerKind::kFullyConnected:
              v = m.weights[l.bias_offset + c];
              for (std::size_t ky = 0; ky < w.kernel_h; ++ky)
                for (std::size_t kx = 0; kx < w.kernel_w; ++kx)
                  for (std::size_t ic = 0; ic < in.c; ++ic) {
                    const long iy = y0 + long(ky * w.dilation_h), ix = x0 + long(kx * w.dilation_w);
                    if (inside(iy, ix))
                      v += double{m.weights[l.weight_offset + ((c * w.kernel_h + ky) * w.kernel_w + kx) * in.c + ic]} *
                           at(l.inputs[0], ic, iy, ix);
                  }
              break;
            case LayerKind::kAdd:
              v = at(l.inputs[0], c, long(oy), long(ox)) + at(l.inputs[1], c, long(oy), long(ox));
              break;
            case LayerKind::kMaxPool:
              v = -1e300;
              for (long iy = y0; iy < y0 + long(w.kernel_h); ++iy)
                for (long ix = x0; ix < x0 + long(w.kernel_w); ++ix)
                  if (inside(iy, ix)) v = std::max(v, at(l.inputs[0], c, iy, ix));
              break;
            case LayerKind::kAvgPool: {
              // count_include_pad: taps over the padded input count.
              int n = 0;
              for (long iy = y0; iy < y0 + long(w.kernel_h); ++iy)
                for (long ix = x0; ix < x0 + long(w.kernel_w); ++ix) {
                  const bool in_padded = iy < long(in.h + w.pad_bottom) && ix < long(in.w + w.pad_right);
                  if (inside(iy, ix)) v += at(l.inputs[0], c, iy, ix);
                  if (l.count_include_pad ? in_padded : inside(iy, ix)) ++n;
                }
              v /= n;
              break;
            }
            case LayerKind::kGlobalAvgPool:
              for (long iy = 0; iy < long(in.h); ++iy)
                for (long ix = 0; ix < long(in.w); ++ix) v += at(l.inputs[0], c, iy, ix);
              v /= double(in.h * in.w);
              break;
            case LayerKind::kFlatten:
            case LayerKind::kL2Normalize: v = at(l.inputs[0], c, 0, 0); break;
          }
          if (l.relu) v = std::max(v, 0.0);
          y[(c * out.h + oy) * out.w + ox] = v;
        }
    if (l.kind == LayerKind::kL2Normalize) {
      double s = 0.0;
      for (double v : y) s += v * v;
      for (double& v : y) v /= std::max(std::sqrt(s), double{l.eps});
    }
  }
  return t[m.outputs[0]];
}

TEST(NetworkFp32, EveryLayerKindMatchesTheDefinitions) {
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    const Model m = test::every_layer_model(seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<float> input(m.tensors[0].elements());
    for (float& v : input) v = u(rng);
    Result<Network> net = Network::create(m);
    ASSERT_TRUE(net) << net.error().message;
    Result<std::span<const float>> out = net->run(input);
    ASSERT_TRUE(out);
    const std::vector<double> want = reference_run(m, input);
    ASSERT_EQ(out->size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i)
      EXPECT_NEAR((*out)[i], want[i], 1e-5) << "seed " << seed << " at " << i;
  }
}

}  // namespace
}  // namespace sparseface::nn
