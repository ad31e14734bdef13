// avx2_madd's two microkernels: layers whose weights all lie in [-64, 64]
// run on vpmaddubsw + vpmaddwd(ones) (ubsw), the others on the s16 pairs
// (madd). Both must give the scalar reference's bytes; the choice is made
// at pack time and exposed as PackedConv::dot_kernel().
#include <gtest/gtest.h>

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "nn/kernels/conv.h"
#include "tests/nn/kernels/conv_cases.h"
#include "tests/nn/kernels/conv_run.h"

namespace sparseface {
namespace {

using testing::ConvCase;

// The worst case for vpmaddubsw's s16 pair sums: every input 255 (zero point
// 0, so that all of it counts) against weights +-limit, channel by channel
// all +limit, all -limit, or alternating; bias 0 and multipliers that put
// the exact accumulators mid-range. A saturating pair would pull the
// +-limit channels towards +-32767 per pair and change their outputs.
ConvCase extreme_case(const ConvShape& shape, int limit, std::uint64_t seed) {
  ConvCase c = testing::make_conv_case(shape, seed);
  const int per_channel = shape.kernel_h * shape.kernel_w * shape.in_c;
  for (auto& x : c.input) x = 255;
  c.input_zero_point = 0;
  for (std::size_t i = 0; i < c.weights.size(); ++i) {
    const int oc = int(i) / per_channel;
    const int sign = oc % 3 == 2 ? (i % 2 ? 1 : -1) : (oc % 3 ? -1 : 1);
    c.weights[i] = std::int8_t(sign * limit);
  }
  for (auto& b : c.bias) b = 0;
  c.requant.output_zero_point = 128;
  c.requant.output_min = 0;
  c.requant.output_max = 255;
  for (auto& q : c.requant.channels) q = quantize_multiplier(100.0 / (255.0 * limit * per_channel)).value();
  return c;
}

PackedConv pack(Isa isa, const ConvCase& c) {
  auto packed = testing::pack_conv_case(isa, c);
  EXPECT_TRUE(packed.ok()) << (packed.ok() ? "" : packed.error().message);
  return std::move(packed).value();
}

class ConvUbsw : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!isa_available(Isa::avx2_madd)) GTEST_SKIP() << "avx2-madd is not available here";
  }
};

TEST_F(ConvUbsw, BitExactAgainstScalarOverSweep) {
  std::uint64_t seed = 5000;
  for (const ConvShape& shape : testing::conv_sweep()) {
    ConvCase c = testing::make_conv_case(shape, seed);
    // Every third case only the extremes +-64.
    testing::redraw_weights(c, kUbswMaxWeight, seed, seed % 3 == 0);
    ++seed;
    SCOPED_TRACE(c.name);
    const PackedConv packed = pack(Isa::avx2_madd, c);
    // A small layer whose weights all happen to lie within +-32 may take
    // ubsw_s16 even with 8-bit inputs (4 * 255 * 32 < 32767).
    if (max_abs_weight(c.weights) > 32) {
      ASSERT_EQ(packed.dot_kernel(), DotKernel::ubsw);
    }
    testing::expect_equals_scalar(packed, c);
  }
}

TEST_F(ConvUbsw, BitExactAtTheExtremes) {
  const ConvShape shapes[] = {
      testing::conv_shape(6, 6, 32, 24, 3, 1, 0),    // direct: a two-ymm block and a one-ymm block
      testing::conv_shape(9, 9, 6, 16, 7, 2, 0),     // im2col (the stem's channel count)
      testing::conv_shape(13, 11, 67, 33, 1, 2, 0),  // 1x1 stride 2, odd channels
      testing::conv_shape(8, 8, 64, 64, 3, 1, 1),    // padded taps
  };
  std::uint64_t seed = 600;
  for (const ConvShape& shape : shapes) {
    const ConvCase c = extreme_case(shape, kUbswMaxWeight, seed++);
    SCOPED_TRACE(c.name);
    const PackedConv packed = pack(Isa::avx2_madd, c);
    ASSERT_EQ(packed.dot_kernel(), DotKernel::ubsw);
    // The reference itself: the all-+64 channel lands at 128 + 100 (without
    // padding, where every tap counts).
    if (shape.pad_top == 0) {
      EXPECT_EQ(testing::run_conv_case(Isa::scalar, c).front(), 228);
    }
    testing::expect_equals_scalar(packed, c);
  }
}

// One weight of 65 (or -65) makes the layer madd's, and the result is still
// exact. Channel 0 (all +64, or -64 for the -65 case) holds it next to a
// 64 of the same sign: on vpmaddubsw that pair would be 255 * 129 = 32895,
// saturated to 32767. Channel 0's bias cancels its exact sum and its
// multiplier is 1/32, so the exact output is 128 and a saturated pair would
// move it by 4.
TEST_F(ConvUbsw, OneWeightBeyond64FallsBackToMadd) {
  const ConvShape shapes[] = {
      testing::conv_shape(6, 6, 32, 24, 3, 1, 0),
      testing::conv_shape(9, 9, 6, 16, 7, 2, 0),
  };
  std::uint64_t seed = 700;
  for (const ConvShape& shape : shapes) {
    for (int beyond : {65, -65}) {
      ConvCase c = extreme_case(shape, kUbswMaxWeight, seed++);
      const int per_channel = shape.kernel_h * shape.kernel_w * shape.in_c;
      for (int i = 0; i < per_channel; ++i) c.weights[std::size_t(i)] = std::int8_t(beyond > 0 ? 64 : -64);
      c.weights[0] = std::int8_t(beyond);
      std::int32_t sum = 0;
      for (int i = 0; i < per_channel; ++i) sum += 255 * c.weights[std::size_t(i)];
      c.bias[0] = -sum;
      c.requant.channels[0] = quantize_multiplier(1.0 / 32.0).value();
      SCOPED_TRACE(c.name + " with a weight " + std::to_string(beyond));
      EXPECT_EQ(testing::run_conv_case(Isa::scalar, c).front(), 128);
      const PackedConv packed = pack(Isa::avx2_madd, c);
      EXPECT_EQ(packed.dot_kernel(), DotKernel::madd);
      testing::expect_equals_scalar(packed, c);
    }
  }
}

TEST_F(ConvUbsw, PackTimeChoiceFollowsTheWeights) {
  ConvCase c = testing::make_conv_case(testing::conv_shape(5, 5, 8, 8, 3, 1, 1), 9);
  for (auto& w : c.weights) w = 0;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw_s16);  // all zero: 4 * 255 * 0 fits
  c.weights.back() = 32;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw_s16);  // 4 * 255 * 32 = 32640
  c.weights.back() = 33;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw);
  c.weights.back() = 64;
  c.weights.front() = -64;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw);  // the limits included
  c.weights.back() = 65;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::madd);
  c.weights.back() = 64;
  c.weights.front() = -65;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::madd);
  c.weights.front() = -127;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::madd);
  // Packed as one byte per weight instead of two.
  c.weights.front() = 64;
  const std::size_t ubsw_bytes = pack(Isa::avx2_madd, c).packed_bytes();
  c.weights.front() = 100;
  EXPECT_EQ(pack(Isa::avx2_madd, c).packed_bytes(), 2 * ubsw_bytes);
  // The other paths have one dot product.
  EXPECT_EQ(pack(Isa::scalar, c).dot_kernel(), DotKernel::native);
}

TEST(WeightsFitUbsw, TheRangeIsInclusive) {
  const std::vector<std::int8_t> inside = {-64, 0, 64, 63, -63};
  EXPECT_TRUE(weights_fit_ubsw(inside));
  EXPECT_TRUE(weights_fit_ubsw({}));
  for (std::int8_t w : {std::int8_t(65), std::int8_t(-65), std::int8_t(127), std::int8_t(-127)}) {
    std::vector<std::int8_t> v = inside;
    v.push_back(w);
    EXPECT_FALSE(weights_fit_ubsw(v)) << int(w);
  }
}

}  // namespace
}  // namespace sparseface
