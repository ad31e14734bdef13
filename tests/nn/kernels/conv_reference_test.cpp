// The scalar reference convolution against an independent formula written
// here: the input is materialised with its padding (filled with zp_in, i.e.
// real zero), the sum is taken in int64 over the padded image, and the
// requantisation is recomputed from its closed form
//   t = floor((acc * M0 + 2^30) / 2^31),  out = zp + round_half_away(t / 2^r)
// (the floor form equals gemmlowp's nudge-and-truncate; see requant_test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "nn/kernels/conv.h"
#include "tests/nn/kernels/conv_cases.h"

namespace sparseface {
namespace {

using testing::ConvCase;

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

std::int64_t round_half_away(std::int64_t x, int exponent) {
  if (exponent == 0) return x;
  const std::int64_t d = std::int64_t{1} << exponent;
  const std::int64_t mag = (std::llabs(x) + d / 2) / d;
  return x < 0 ? -mag : mag;
}

std::uint8_t independent_requant(std::int64_t acc, QuantizedMultiplier m, const Requant& r) {
  std::int64_t x = acc;
  if (m.shift > 0) x = std::clamp<std::int64_t>(x << m.shift, INT32_MIN, INT32_MAX);
  const std::int64_t t = floor_div(x * m.multiplier + (std::int64_t{1} << 30), std::int64_t{1} << 31);
  const std::int64_t v = r.output_zero_point + round_half_away(t, m.shift < 0 ? -m.shift : 0);
  return std::uint8_t(std::clamp<std::int64_t>(v, r.output_min, r.output_max));
}

std::vector<std::uint8_t> independent_conv(const ConvCase& c) {
  const ConvShape& s = c.shape;
  const int ph = s.in_h + s.pad_top + s.pad_bottom, pw = s.in_w + s.pad_left + s.pad_right;
  std::vector<std::int64_t> padded(std::size_t(ph) * pw * s.in_c, 0);  // (q - zp): 0 in the padding
  for (int y = 0; y < s.in_h; ++y)
    for (int x = 0; x < s.in_w; ++x)
      for (int ch = 0; ch < s.in_c; ++ch)
        padded[(std::size_t(y + s.pad_top) * pw + (x + s.pad_left)) * s.in_c + ch] =
            std::int64_t(c.input[(std::size_t(y) * s.in_w + x) * s.in_c + ch]) - c.input_zero_point;
  std::vector<std::uint8_t> out(s.output_size());
  for (int oc = 0; oc < s.out_c; ++oc) {
    for (int oy = 0; oy < s.out_h(); ++oy) {
      for (int ox = 0; ox < s.out_w(); ++ox) {
        std::int64_t acc = c.bias[std::size_t(oc)];
        for (int ky = 0; ky < s.kernel_h; ++ky)
          for (int kx = 0; kx < s.kernel_w; ++kx)
            for (int ch = 0; ch < s.in_c; ++ch) {
              const int y = oy * s.stride_h + ky * s.dilation_h, x = ox * s.stride_w + kx * s.dilation_w;
              acc += padded[(std::size_t(y) * pw + x) * s.in_c + ch] *
                     c.weights[((std::size_t(oc) * s.kernel_h + ky) * s.kernel_w + kx) * s.in_c + ch];
            }
        out[(std::size_t(oy) * s.out_w() + ox) * s.out_c + oc] =
            independent_requant(acc, c.requant.channels[std::size_t(oc)], c.requant);
      }
    }
  }
  return out;
}

TEST(ConvReference, MatchesIndependentFormulaOverSweep) {
  std::uint64_t seed = 1;
  int cases = 0;
  for (const ConvShape& shape : testing::conv_sweep()) {
    const ConvCase c = testing::make_conv_case(shape, seed++);
    SCOPED_TRACE(c.name);
    auto packed = pack_conv(Isa::scalar, c.shape, c.weights, c.bias, c.input_zero_point, c.requant);
    ASSERT_TRUE(packed.ok()) << packed.error().message;
    std::vector<std::uint8_t> out(shape.output_size(), 0xAA);
    std::vector<std::byte> scratch(packed->scratch_bytes());
    conv_u8(*packed, c.input.data(), out.data(), scratch.data());
    const std::vector<std::uint8_t> expected = independent_conv(c);
    ASSERT_EQ(out, expected);
    ++cases;
  }
  EXPECT_GT(cases, 140);
}

// The outputs are not all clamped: the parameters make a real test.
TEST(ConvReference, SweepOutputsSpreadOverTheRange) {
  const ConvCase c = testing::make_conv_case(testing::conv_shape(9, 9, 32, 32, 3, 1, 1), 99);
  auto packed = pack_conv(Isa::scalar, c.shape, c.weights, c.bias, c.input_zero_point, c.requant);
  ASSERT_TRUE(packed.ok());
  std::vector<std::uint8_t> out(c.shape.output_size());
  conv_u8(*packed, c.input.data(), out.data(), nullptr);
  std::vector<int> seen(256, 0);
  for (std::uint8_t v : out) seen[v] = 1;
  int distinct = 0;
  for (int s : seen) distinct += s;
  EXPECT_GT(distinct, 60);
}

// Against real arithmetic: a 1x1 conv of known values gives the rounded real
// result of scale_in * w_scale * sum / scale_out.
TEST(ConvReference, AgreesWithRealArithmetic) {
  ConvShape s = testing::conv_shape(1, 1, 3, 2, 1, 1, 0);
  const std::vector<std::int8_t> w = {10, -20, 30, 1, 2, 3};
  const std::vector<std::int32_t> bias = {100, -50};
  const std::vector<std::uint8_t> in = {130, 120, 140};  // zp 128 -> 2, -8, 12
  const float w_scales[] = {0.01f, 0.02f};
  auto rq = make_requant(0.5, w_scales, 0.25, 100, false);
  ASSERT_TRUE(rq.ok());
  auto packed = pack_conv(Isa::scalar, s, w, bias, 128, *rq);
  ASSERT_TRUE(packed.ok());
  std::uint8_t out[2];
  conv_u8(*packed, in.data(), out, nullptr);
  // acc0 = 100 + 20 + 160 + 360 = 640 -> 640 * 0.5 * 0.01 / 0.25 = 12.8 -> 113
  // acc1 = -50 + 2 - 16 + 36 = -28 -> -28 * 0.5 * 0.02 / 0.25 = -1.12 -> 99
  EXPECT_EQ(out[0], 113);
  EXPECT_EQ(out[1], 99);
}

TEST(ConvReference, PackRejectsBadArguments) {
  const ConvShape s = testing::conv_shape(5, 5, 4, 8, 3, 1, 1);
  const ConvCase c = testing::make_conv_case(s, 5);
  auto run = [&](const ConvShape& shape, std::span<const std::int8_t> w, std::span<const std::int32_t> b, int zp,
                 const Requant& r) { return pack_conv(Isa::scalar, shape, w, b, zp, r).ok(); };
  EXPECT_TRUE(run(s, c.weights, c.bias, c.input_zero_point, c.requant));
  EXPECT_FALSE(run(s, std::span(c.weights).first(c.weights.size() - 1), c.bias, 0, c.requant));
  EXPECT_FALSE(run(s, c.weights, std::span(c.bias).first(7), 0, c.requant));
  EXPECT_FALSE(run(s, c.weights, c.bias, 256, c.requant));
  EXPECT_FALSE(run(s, c.weights, c.bias, -1, c.requant));
  std::vector<std::int8_t> bad_w = c.weights;
  bad_w[17] = -128;
  EXPECT_FALSE(run(s, bad_w, c.bias, 0, c.requant));
  std::vector<std::int32_t> big_bias = c.bias;
  big_bias[3] = INT32_MAX - 1000;
  EXPECT_FALSE(run(s, c.weights, big_bias, 0, c.requant));
  Requant short_rq = c.requant;
  short_rq.channels.pop_back();
  EXPECT_FALSE(run(s, c.weights, c.bias, 0, short_rq));
  Requant bad_rq = c.requant;
  bad_rq.channels[0].multiplier = 12345;
  EXPECT_FALSE(run(s, c.weights, c.bias, 0, bad_rq));
  ConvShape bad = s;
  bad.stride_h = 0;
  EXPECT_FALSE(check_conv_shape(bad).ok());
  bad = s;
  bad.pad_left = 3;  // >= kernel
  EXPECT_FALSE(check_conv_shape(bad).ok());
  bad = s;
  bad.in_h = 1;
  bad.pad_top = bad.pad_bottom = 0;  // kernel taller than the input
  EXPECT_FALSE(check_conv_shape(bad).ok());
  bad = s;
  bad.in_c = -4;
  EXPECT_FALSE(check_conv_shape(bad).ok());
}

}  // namespace
}  // namespace sparseface
