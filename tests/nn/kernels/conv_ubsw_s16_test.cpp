// avx2_madd's third microkernel, ubsw_s16: two vpmaddubsw pair sums added in
// s16 before vpmaddwd(ones). pack_conv picks it when the caller promises
// inputs up to input_max and 4 * input_max * max |w| <= 32767 (7-bit
// activations and weights: 4 * 127 * 64 = 32512), and the layer's taps are
// whole groups of eight k. It must give the scalar reference's bytes; an
// s16 sum that wrapped would change them by thousands of accumulator steps.
#include <gtest/gtest.h>

#include <cstdint>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "nn/kernels/conv.h"
#include "tests/nn/kernels/conv_cases.h"
#include "tests/nn/kernels/conv_run.h"

namespace sparseface {
namespace {

using testing::ConvCase;

PackedConv pack(Isa isa, const ConvCase& c) {
  auto packed = testing::pack_conv_case(isa, c);
  EXPECT_TRUE(packed.ok()) << (packed.ok() ? "" : packed.error().message);
  return std::move(packed).value();
}

// The case with its input codes and zero point redrawn within [0, input_max].
void limit_inputs(ConvCase& c, int input_max, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> code(0, input_max);
  for (auto& x : c.input) x = std::uint8_t(code(rng));
  c.input_zero_point = code(rng);
  c.input_max = input_max;
}

// Direct layers keep in_c bytes a tap, so only in_c % 8 == 0 of those; row
// taps and im2col pad their taps to eight.
DotKernel expected_kernel(const ConvShape& s) {
  const bool direct = s.in_c % 4 == 0;
  return direct && s.in_c % 8 != 0 ? DotKernel::ubsw : DotKernel::ubsw_s16;
}

class ConvUbswS16 : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!isa_available(Isa::avx2_madd)) GTEST_SKIP() << "avx2-madd is not available here";
  }
};

// 7-bit activations and weights over the whole shape sweep; every third case
// only the extremes +-64.
TEST_F(ConvUbswS16, BitExactAgainstScalarOverSweep) {
  std::uint64_t seed = 9000;
  int s16_layers = 0;
  for (const ConvShape& shape : testing::conv_sweep()) {
    ConvCase c = testing::make_conv_case(shape, seed);
    testing::redraw_weights(c, kUbswMaxWeight, seed, seed % 3 == 0);
    limit_inputs(c, 127, seed);
    ++seed;
    SCOPED_TRACE(c.name);
    const PackedConv packed = pack(Isa::avx2_madd, c);
    ASSERT_EQ(packed.dot_kernel(), expected_kernel(shape));
    s16_layers += packed.dot_kernel() == DotKernel::ubsw_s16;
    testing::expect_equals_scalar(packed, c);
  }
  EXPECT_GT(s16_layers, 100);  // most of the sweep's 144 layers
}

// The worst case for the s16 sums: every input at input_max (zero point 0)
// against weights at the limit, channel by channel all +limit, all -limit or
// alternating; each sum of four products is then 4 * input_max * limit, at
// most 32767. The all-+limit channels' outputs are checked against the
// exact value too, so that the reference is not the only witness.
TEST_F(ConvUbswS16, BitExactAtTheExtremes) {
  const ConvShape shapes[] = {
      testing::conv_shape(6, 6, 32, 24, 3, 1, 0),    // direct: a 3-ymm block
      testing::conv_shape(9, 9, 6, 16, 7, 2, 0),     // row taps of 42 bytes, padded to 48
      testing::conv_shape(9, 9, 1, 64, 7, 2, 3),     // the 1-channel stem's shape, padded
      testing::conv_shape(13, 11, 72, 33, 1, 2, 0),  // 1x1 stride 2, a one-ymm block
      testing::conv_shape(8, 8, 64, 64, 3, 1, 1),    // padded taps
  };
  struct Limits {
    int input_max, weight;
  };
  std::uint64_t seed = 800;
  for (const Limits l : {Limits{127, 64}, Limits{127, 63}, Limits{64, 127}}) {
    for (const ConvShape& shape : shapes) {
      ConvCase c = testing::make_conv_case(shape, seed++);
      const int per_channel = shape.kernel_h * shape.kernel_w * shape.in_c;
      for (auto& x : c.input) x = std::uint8_t(l.input_max);
      c.input_zero_point = 0;
      c.input_max = l.input_max;
      for (std::size_t i = 0; i < c.weights.size(); ++i) {
        const int oc = int(i) / per_channel;
        const int sign = oc % 3 == 2 ? (i % 2 ? 1 : -1) : (oc % 3 ? -1 : 1);
        c.weights[i] = std::int8_t(sign * l.weight);
      }
      for (auto& b : c.bias) b = 0;
      c.requant.output_zero_point = 128;
      c.requant.output_min = 0;
      c.requant.output_max = 255;
      for (auto& q : c.requant.channels)
        q = quantize_multiplier(100.0 / (double(l.input_max) * l.weight * per_channel)).value();
      SCOPED_TRACE(c.name + " inputs " + std::to_string(l.input_max) + " weights " + std::to_string(l.weight));
      const PackedConv packed = pack(Isa::avx2_madd, c);
      ASSERT_EQ(packed.dot_kernel(), DotKernel::ubsw_s16);
      if (shape.pad_top == 0) {
        EXPECT_EQ(testing::run_conv_case(Isa::scalar, c).front(), 228);  // 128 + 100
      }
      testing::expect_equals_scalar(packed, c);
    }
  }
}

TEST_F(ConvUbswS16, PackTimeChoiceFollowsInputsAndWeights) {
  ConvCase c = testing::make_conv_case(testing::conv_shape(5, 5, 16, 8, 3, 1, 1), 11);
  limit_inputs(c, 127, 11);
  testing::redraw_weights(c, 64, 11, /*extremes=*/true);
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw_s16);
  c.input_max = 128;  // 4 * 128 * 64 = 32768: one too many
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw);
  c.input_max = 255;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw);
  c.input_max = 127;
  c.weights.front() = 65;  // 4 * 127 * 65 = 33020, and beyond ubsw's 64
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::madd);
  c.input_max = 63;  // 4 * 63 * 127 = 32004: 8-bit weights on 6-bit inputs
  limit_inputs(c, 63, 12);
  c.weights.front() = 127;
  EXPECT_EQ(pack(Isa::avx2_madd, c).dot_kernel(), DotKernel::ubsw_s16);
  testing::expect_equals_scalar(pack(Isa::avx2_madd, c), c);
  // A direct layer of 12 channels: taps of 12 bytes are not groups of eight.
  ConvCase twelve = testing::make_conv_case(testing::conv_shape(5, 5, 12, 8, 3, 1, 1), 13);
  testing::redraw_weights(twelve, 63, 13);
  limit_inputs(twelve, 127, 13);
  const PackedConv packed = pack(Isa::avx2_madd, twelve);
  EXPECT_EQ(packed.dot_kernel(), DotKernel::ubsw);
  testing::expect_equals_scalar(packed, twelve);
}

TEST(PackConvInputMax, RefusesCodesOutsideTheByteAndAZeroPointAboveIt) {
  const ConvCase c = testing::make_conv_case(testing::conv_shape(4, 4, 8, 8, 3, 1, 1), 21);
  auto with = [&](std::int32_t zp, std::int32_t input_max) {
    return pack_conv(Isa::scalar, c.shape, c.weights, c.bias, zp, c.requant, input_max);
  };
  EXPECT_TRUE(with(127, 127).ok());
  EXPECT_TRUE(with(0, 1).ok());
  EXPECT_FALSE(with(128, 127).ok());
  EXPECT_FALSE(with(0, 0).ok());
  const auto too_big = with(0, 256);
  ASSERT_FALSE(too_big.ok());
  EXPECT_NE(too_big.error().message.find("largest input code"), std::string::npos);
}

TEST(FitsUbswS16, TheBoundIsFourProductsInAnS16) {
  static_assert(fits_ubsw_s16(127, 64));
  static_assert(!fits_ubsw_s16(128, 64));
  static_assert(fits_ubsw_s16(255, 32));
  static_assert(!fits_ubsw_s16(255, 33));
  static_assert(fits_ubsw_s16(64, 127));
  static_assert(!fits_ubsw_s16(65, 127));
  EXPECT_EQ(max_abs_weight(std::vector<std::int8_t>{3, -90, 17}), 90);
  EXPECT_EQ(max_abs_weight({}), 0);
}

}  // namespace
}  // namespace sparseface
