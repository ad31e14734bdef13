// train/nets.py's ResNet18 graph as export_nn.py writes it (batch norm
// folded, ReLU fused), built in C++ with seeded random weights: the networks
// the benchmarks time (timing does not depend on the weights' values), with
// no PyTorch needed.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "nn/model.h"
#include "nn/quantize.h"

namespace sparseface::nn {

struct ResNetSpec {
  std::string name;
  std::uint32_t in_channels = 6, width = 32, size = 64, fc_dim = 512, outputs = 7;
  bool embedding = false;
};

inline Model resnet18(const ResNetSpec& spec, std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  Model m;
  auto tensor = [&](std::uint32_t c, std::uint32_t h, std::uint32_t w) {
    m.tensors.push_back({c, h, w});
    return static_cast<std::uint32_t>(m.tensors.size() - 1);
  };
  auto weights = [&](std::size_t count, float scale) {
    std::normal_distribution<float> n(0.0f, scale);
    const std::uint64_t at = m.weights.size();
    for (std::size_t i = 0; i < count; ++i) m.weights.push_back(n(rng));
    return at;
  };
  auto with_weights = [&](Layer l, std::uint32_t k) {
    const std::uint32_t cin = m.tensors[l.inputs[0]].c, cout = m.tensors[l.output].c;
    l.weight_count = std::uint64_t{cout} * k * k * cin;
    l.weight_offset = weights(l.weight_count, std::sqrt(2.0f / static_cast<float>(k * k * cin)));
    l.bias_count = cout;
    l.bias_offset = weights(cout, 0.05f);
    m.layers.push_back(l);
    return l.output;
  };
  auto conv = [&](std::uint32_t in, std::uint32_t cout, std::uint32_t k, std::uint32_t stride, std::uint32_t pad,
                  bool relu) {
    const TensorShape s = m.tensors[in];
    const std::uint32_t oh = (s.h + 2 * pad - k) / stride + 1, ow = (s.w + 2 * pad - k) / stride + 1;
    Layer l;
    l.kind = LayerKind::kConv2d;
    l.inputs = {in};
    l.output = tensor(cout, oh, ow);
    l.window = Window{k, k, stride, stride, pad, pad, pad, pad, 1, 1};
    l.relu = relu;
    return with_weights(l, k);
  };
  auto simple = [&](LayerKind kind, std::vector<std::uint32_t> inputs, TensorShape out, Window w = {},
                    bool relu = false) {
    Layer l;
    l.kind = kind;
    l.inputs = std::move(inputs);
    l.output = tensor(out.c, out.h, out.w);
    l.window = w;
    l.relu = relu;
    m.layers.push_back(l);
    return l.output;
  };
  std::uint32_t x = tensor(spec.in_channels, spec.size, spec.size);
  x = conv(x, spec.width, 7, 2, 3, true);
  const TensorShape s = m.tensors[x];
  x = simple(LayerKind::kMaxPool, {x}, {s.c, (s.h - 1) / 2 + 1, (s.w - 1) / 2 + 1},
             Window{3, 3, 2, 2, 1, 1, 1, 1, 1, 1});
  std::uint32_t cin = spec.width;
  for (int stage = 0; stage < 4; ++stage) {
    const std::uint32_t c = spec.width << stage;
    for (int block = 0; block < 2; ++block) {
      const std::uint32_t stride = stage > 0 && block == 0 ? 2 : 1;
      const std::uint32_t identity = (stride != 1 || cin != c) ? conv(x, c, 1, stride, 0, false) : x;
      const std::uint32_t y = conv(conv(x, c, 3, stride, 1, true), c, 3, 1, 1, false);
      x = simple(LayerKind::kAdd, {y, identity}, m.tensors[y], {}, true);
      cin = c;
    }
  }
  x = simple(LayerKind::kGlobalAvgPool, {x}, {cin, 1, 1});
  x = simple(LayerKind::kFlatten, {x}, {cin, 1, 1});
  auto fc = [&](std::uint32_t in, std::uint32_t out, bool relu) {
    Layer l;
    l.kind = LayerKind::kFullyConnected;
    l.inputs = {in};
    l.output = tensor(out, 1, 1);
    l.relu = relu;
    return with_weights(l, 1);
  };
  if (spec.embedding) {
    x = fc(x, spec.fc_dim, false);
    Layer l;
    l.kind = LayerKind::kL2Normalize;
    l.inputs = {x};
    l.output = tensor(spec.fc_dim, 1, 1);
    l.eps = 1e-12f;
    m.layers.push_back(l);
    x = l.output;
  } else {
    x = fc(fc(x, spec.fc_dim, true), spec.outputs, false);
  }
  m.outputs = {x};
  return m;
}

inline std::vector<float> random_input(const TensorShape& s, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> v(s.elements());
  for (float& x : v) x = u(rng);
  return v;
}

// resnet18(spec, seed) with its int8 section, calibrated (min/max) on
// `calibration`, the weights at `weight_bits` (8: [-127, 127]; 7: [-63, 63],
// which the AVX2-only kernels run on vpmaddubsw).
inline Result<Model> quantized_resnet18(const ResNetSpec& spec, std::span<const float> calibration, int weight_bits = 8,
                                        std::uint32_t seed = 1) {
  Model m = resnet18(spec, seed);
  CalibrationOptions options;
  options.weight_bits = weight_bits;
  Result<QuantParams> q = calibrate(m, calibration, options);
  if (!q) return q.error();
  m.quant = std::move(q).value();
  return m;
}

// The networks of issue 3's benchmark: the paper's DRNet and FRNet
// (ResNet-18, 256 x 256) and the half-width DRNet and FRNet this project
// ships (64 x 64).
inline std::vector<ResNetSpec> benchmark_networks() {
  return {
      {"drnet_half_6x64", 6, 32, 64, 512, 7, false},
      {"resnet18_6x256", 6, 64, 256, 512, 7, false},
      {"resnet18_1x256", 1, 64, 256, 512, 7, true},
      {"frnet_half_1x64", 1, 32, 64, 512, 7, true},  // the shipped FRNet's shape
  };
}

}  // namespace sparseface::nn
