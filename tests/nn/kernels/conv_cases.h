// Generated convolution cases for the kernel tests: a sweep over channel
// counts that are and are not multiples of the vector widths (4, 16, 64),
// odd and even sizes, strides 1 and 2, 1x1, 3x3 and 7x7 kernels, symmetric
// and asymmetric padding and dilation; with random tensors and requantisation
// parameters that spread the outputs over the uint8 range.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "nn/kernels/conv.h"

namespace sparseface::testing {

struct ConvCase {
  ConvShape shape;
  std::vector<std::int8_t> weights;  // OHWI
  std::vector<std::int32_t> bias;
  std::vector<std::uint8_t> input;  // NHWC
  std::int32_t input_zero_point = 0;
  Requant requant;
  std::string name;
  std::int32_t input_max = 255;  // pack_conv's promise: no input code above it
};

inline std::string describe(const ConvShape& s) {
  return std::to_string(s.in_h) + "x" + std::to_string(s.in_w) + "x" + std::to_string(s.in_c) + "->" +
         std::to_string(s.out_c) + " k" + std::to_string(s.kernel_h) + "x" + std::to_string(s.kernel_w) + " s" +
         std::to_string(s.stride_h) + "," + std::to_string(s.stride_w) + " p" + std::to_string(s.pad_top) + "," +
         std::to_string(s.pad_left) + "," + std::to_string(s.pad_bottom) + "," + std::to_string(s.pad_right) + " d" +
         std::to_string(s.dilation_h) + "," + std::to_string(s.dilation_w);
}

// Fills tensors and parameters for `shape` from `seed`.
inline ConvCase make_conv_case(const ConvShape& shape, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  ConvCase c;
  c.shape = shape;
  c.name = describe(shape);
  std::uniform_int_distribution<int> byte(0, 255), weight(-127, 127), zp(0, 255);
  c.input_zero_point = zp(rng);
  c.input.resize(shape.input_size());
  for (auto& x : c.input) x = std::uint8_t(byte(rng));
  c.weights.resize(shape.weight_count());
  for (auto& w : c.weights) w = std::int8_t(weight(rng));
  // A few layers with only extreme weights, the worst case for accumulation.
  if (seed % 7 == 3) {
    for (auto& w : c.weights) w = (rng() & 1) ? 127 : -127;
  }
  std::uniform_int_distribution<int> bias(-20000, 20000);
  c.bias.resize(std::size_t(shape.out_c));
  for (auto& b : c.bias) b = bias(rng);
  // Typical accumulator spread ~ 74 * 73 * sqrt(K): scale it to ~ +-100 output
  // steps, channel by channel a factor 1/4..4 apart; some channels far larger
  // multipliers (saturation, left shifts) or tiny ones.
  const double k = double(shape.kernel_h) * shape.kernel_w * shape.in_c;
  const double base = 100.0 / (74.0 * 73.0 * std::sqrt(k));
  std::uniform_real_distribution<double> factor(-2.0, 2.0);
  c.requant.output_zero_point = zp(rng);
  const bool relu = (rng() % 3) == 0;
  c.requant.output_min = relu ? c.requant.output_zero_point : 0;
  c.requant.output_max = (rng() % 5 == 0) ? std::max(c.requant.output_min, 200) : 255;
  for (int oc = 0; oc < shape.out_c; ++oc) {
    double m = base * std::exp2(factor(rng));
    if (oc % 11 == 5) m *= 4096.0;  // multiplier >= 1 for small K: left shift
    if (oc % 13 == 7) m = 1e-11;    // flushes to zero
    c.requant.channels.push_back(quantize_multiplier(m).value());
  }
  return c;
}

// The case's weights redrawn uniformly in [-limit, limit] (limit <= 127), or
// with `extremes` only +-limit: for the avx2-madd ubsw kernel (limit 64) and
// 7-bit quantisation (63).
inline void redraw_weights(ConvCase& c, int limit, std::uint64_t seed, bool extremes = false) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> weight(-limit, limit);
  for (auto& w : c.weights) w = std::int8_t(extremes ? ((rng() & 1) ? limit : -limit) : weight(rng));
}

inline ConvShape conv_shape(int h, int w, int ic, int oc, int k, int stride, int pad, int dilation = 1) {
  ConvShape s;
  s.in_h = h;
  s.in_w = w;
  s.in_c = ic;
  s.out_c = oc;
  s.kernel_h = s.kernel_w = k;
  s.stride_h = s.stride_w = stride;
  s.pad_top = s.pad_left = s.pad_bottom = s.pad_right = pad;
  s.dilation_h = s.dilation_w = dilation;
  return s;
}

// The sweep: every kernel size x stride x padding style with channel pairs
// cycled through, plus fixed edge cases. Small spatial sizes keep the
// reference fast; odd sizes and odd channel counts hit every tail.
inline std::vector<ConvShape> conv_sweep() {
  std::vector<ConvShape> shapes;
  const int in_channels[] = {1, 3, 4, 5, 6, 8, 12, 15, 16, 17, 31, 32, 33, 64, 67};
  const int out_channels[] = {1, 7, 15, 16, 17, 31, 32, 33, 48, 63, 64, 65, 80, 100, 128};
  const int sizes[] = {1, 2, 5, 7, 8, 9, 11, 13};
  int i = 0;
  for (int k : {1, 3, 7}) {
    for (int stride : {1, 2}) {
      for (int pad_style = 0; pad_style < 3; ++pad_style) {
        for (int rep = 0; rep < 8; ++rep, ++i) {
          const int ic = in_channels[(i * 7 + rep) % 15];
          const int oc = out_channels[(i * 4 + rep * 3) % 15];
          int h = sizes[(i + rep) % 8], w = sizes[(i * 3 + rep + 1) % 8];
          const int pad = pad_style == 0 ? 0 : k / 2;
          ConvShape s = conv_shape(h, w, ic, oc, k, stride, pad);
          if (pad_style == 2) {  // asymmetric (TF "same" with stride 2), plus dilation on 3x3
            s.pad_top = s.pad_left = std::max(0, k / 2 - 1);
            s.pad_bottom = k / 2;
            s.pad_right = std::min(k - 1, k / 2 + 1);
            if (k == 3 && rep % 2 == 0) {
              s.dilation_h = 2;
              s.dilation_w = 1 + rep % 3;
              s.pad_top = s.pad_bottom = 2;
              s.pad_left = s.pad_right = s.dilation_w;
            }
          }
          // Grow tiny inputs until the kernel fits.
          while (s.in_h + s.pad_top + s.pad_bottom < s.dilation_h * (s.kernel_h - 1) + 1) ++s.in_h;
          while (s.in_w + s.pad_left + s.pad_right < s.dilation_w * (s.kernel_w - 1) + 1) ++s.in_w;
          shapes.push_back(s);
        }
      }
    }
  }
  // ResNet-like edge cases: stems on 1 and 6 channels, a fully connected layer,
  // a 1x1 stride-2 downsample, wide channels, and a 1-pixel output row.
  shapes.push_back(conv_shape(19, 17, 6, 64, 7, 2, 3));
  shapes.push_back(conv_shape(18, 21, 1, 64, 7, 2, 3));
  shapes.push_back(conv_shape(1, 1, 512, 10, 1, 1, 0));
  shapes.push_back(conv_shape(1, 1, 100, 129, 1, 1, 0));
  shapes.push_back(conv_shape(9, 9, 64, 128, 1, 2, 0));
  shapes.push_back(conv_shape(6, 6, 256, 256, 3, 1, 1));
  shapes.push_back(conv_shape(7, 5, 128, 96, 3, 2, 1));
  shapes.push_back(conv_shape(3, 40, 20, 24, 3, 1, 1));
  return shapes;
}

}  // namespace sparseface::testing
