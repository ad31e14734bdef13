// Shared by the nn tests: small hand-built graphs with seeded weights, byte
// access to files, and the path of the PyTorch-made fixtures.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include "common/file_bytes.h"
#include "common/scratch_dir.h"
#include "nn/model.h"

namespace sparseface::nn::test {

inline std::filesystem::path scratch_dir() { return sparseface::testing::scratch_dir("nn"); }

using sparseface::testing::read_bytes;
using sparseface::testing::write_bytes;

// Appends `count` uniform(-scale, scale) weights, returning their offset.
inline std::uint64_t add_weights(Model& m, std::uint64_t count, float scale, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-scale, scale);
  const std::uint64_t at = m.weights.size();
  for (std::uint64_t i = 0; i < count; ++i) m.weights.push_back(u(rng));
  return at;
}

inline Layer conv_layer(Model& m, std::uint32_t in, std::uint32_t out, Window w, bool relu, std::mt19937& rng) {
  Layer l;
  l.kind = LayerKind::kConv2d;
  l.inputs = {in};
  l.output = out;
  l.window = w;
  l.relu = relu;
  const std::uint64_t cin = m.tensors[in].c, cout = m.tensors[out].c;
  l.weight_count = cout * w.kernel_h * w.kernel_w * cin;
  l.weight_offset = add_weights(m, l.weight_count, 1.0f / static_cast<float>(w.kernel_h * w.kernel_w * cin), rng);
  l.bias_count = cout;
  l.bias_offset = add_weights(m, cout, 0.1f, rng);
  return l;
}

// Every layer kind once: conv 3x3/2 + ReLU, max pool, conv 1x1, residual
// add + ReLU, avg pool, global avg pool, flatten, fc + ReLU, fc, L2 normalise.
// Input 3 x 17 x 15 (odd sizes on purpose).
inline Model every_layer_model(std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  Model m;
  m.tensors = {{3, 17, 15}, {8, 9, 8}, {8, 5, 4},  {8, 5, 4}, {8, 5, 4}, {8, 3, 2},
               {8, 1, 1},   {8, 1, 1}, {12, 1, 1}, {5, 1, 1}, {5, 1, 1}};
  Window c3{3, 3, 2, 2, 1, 1, 1, 1, 1, 1};
  m.layers.push_back(conv_layer(m, 0, 1, c3, true, rng));
  Layer pool;
  pool.kind = LayerKind::kMaxPool;
  pool.inputs = {1};
  pool.output = 2;
  pool.window = Window{3, 2, 2, 2, 1, 0, 1, 0, 1, 1};
  m.layers.push_back(pool);
  m.layers.push_back(conv_layer(m, 2, 3, Window{}, false, rng));
  Layer add;
  add.kind = LayerKind::kAdd;
  add.inputs = {2, 3};
  add.output = 4;
  add.relu = true;
  m.layers.push_back(add);
  Layer avg;
  avg.kind = LayerKind::kAvgPool;
  avg.inputs = {4};
  avg.output = 5;
  avg.window = Window{2, 2, 2, 2, 1, 0, 0, 0, 1, 1};
  m.layers.push_back(avg);
  Layer gap;
  gap.kind = LayerKind::kGlobalAvgPool;
  gap.inputs = {5};
  gap.output = 6;
  m.layers.push_back(gap);
  Layer flat;
  flat.kind = LayerKind::kFlatten;
  flat.inputs = {6};
  flat.output = 7;
  m.layers.push_back(flat);
  Layer fc1 = conv_layer(m, 7, 8, Window{}, true, rng);
  fc1.kind = LayerKind::kFullyConnected;
  m.layers.push_back(fc1);
  Layer fc2 = conv_layer(m, 8, 9, Window{}, false, rng);
  fc2.kind = LayerKind::kFullyConnected;
  m.layers.push_back(fc2);
  Layer l2;
  l2.kind = LayerKind::kL2Normalize;
  l2.inputs = {9};
  l2.output = 10;
  l2.eps = 1e-12f;
  m.layers.push_back(l2);
  m.outputs = {10};
  return m;
}

// max_code below 255 on every other tensor (zero points within it) makes
// the section one that needs format version 2.
inline QuantParams some_quant(const Model& m, std::int32_t max_code = 255) {
  QuantParams q;
  for (std::size_t t = 0; t < m.tensors.size(); ++t) {
    const std::int32_t top = t % 2 == 0 ? max_code : 255;
    q.tensors.push_back({0.01f * static_cast<float>(t + 1), static_cast<std::int32_t>(t * 7 % (top + 1)), top});
  }
  for (const Layer& l : m.layers) {
    std::vector<float> s;
    if (l.kind == LayerKind::kConv2d || l.kind == LayerKind::kFullyConnected)
      for (std::uint32_t c = 0; c < m.tensors[l.output].c; ++c) s.push_back(0.001f * static_cast<float>(c + 1));
    q.weight_scales.push_back(s);
  }
  return q;
}

// The weight and activation widths the int8 tests sweep.
struct Width {
  const char* name;
  int weight_bits, activation_bits;
};
inline constexpr Width kWidths[] = {{"8-bit", 8, 8}, {"7-bit weights", 7, 8}, {"7-bit weights+activations", 7, 7}};

}  // namespace sparseface::nn::test
