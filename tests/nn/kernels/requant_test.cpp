// The requantisation helper against real arithmetic and gemmlowp's
// definitions (written independently here in 128-bit / long double form).
#include "nn/kernels/requant.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace sparseface {
namespace {

__extension__ typedef __int128 Int128;  // exact products of two int32 and more

constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();

TEST(Requant, QuantizeMultiplierRepresentsTheReal) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> log2m(-31.0, 29.0);
  for (int i = 0; i < 10000; ++i) {
    const double real = std::exp2(log2m(rng));
    auto q = quantize_multiplier(real);
    ASSERT_TRUE(q.ok());
    EXPECT_GE(q->multiplier, 1 << 30);
    const double back = double(q->multiplier) * std::exp2(q->shift - 31);
    EXPECT_LE(std::abs(back - real) / real, std::exp2(-31)) << real;
  }
  EXPECT_EQ(quantize_multiplier(0.0)->multiplier, 0);
  EXPECT_EQ(quantize_multiplier(1e-12)->multiplier, 0);  // below 2^-32: flushed
  // Just under 1.0 rounds up to 2^31 and is renormalised.
  auto one = quantize_multiplier(1.0 - 1e-12);
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->multiplier, 1 << 30);
  EXPECT_EQ(one->shift, 1);
  EXPECT_FALSE(quantize_multiplier(-0.5).ok());
  EXPECT_FALSE(quantize_multiplier(std::nan("")).ok());
  EXPECT_FALSE(quantize_multiplier(INFINITY).ok());
  EXPECT_FALSE(quantize_multiplier(std::exp2(31)).ok());
}

// gemmlowp: SRDHM(a, b) = (a*b + nudge) / 2^31 truncated, nudge = +-2^30 (-2^30 + 1).
TEST(Requant, SaturatingRoundingDoublingHighMulMatchesDefinition) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 100000; ++i) {
    const std::int32_t a = std::int32_t(rng()), b = std::int32_t(rng());
    const Int128 ab = Int128(a) * b;
    const Int128 nudge = ab >= 0 ? (Int128(1) << 30) : (1 - (Int128(1) << 30));
    const Int128 expected = (ab + nudge) / (Int128(1) << 31);
    if (a == kMin && b == kMin) continue;
    ASSERT_EQ(saturating_rounding_doubling_high_mul(a, b), std::int32_t(expected)) << a << " " << b;
  }
  EXPECT_EQ(saturating_rounding_doubling_high_mul(kMin, kMin), kMax);
  EXPECT_EQ(saturating_rounding_doubling_high_mul(1 << 30, 1 << 30), 1 << 29);
  EXPECT_EQ(saturating_rounding_doubling_high_mul(1, 1 << 30), 1);    // 0.5 rounds up
  EXPECT_EQ(saturating_rounding_doubling_high_mul(-1, 1 << 30), 0);   // -0.5 rounds up too
  EXPECT_EQ(saturating_rounding_doubling_high_mul(-3, 1 << 30), -1);  // -1.5 rounds up
}

TEST(Requant, RoundingDivideByPotRoundsHalfAwayFromZero) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 100000; ++i) {
    const std::int32_t x = std::int32_t(rng());
    const int e = int(rng() % 32);
    const long double q = std::ldexp((long double)x, -e);
    const long double expected = std::round(q);  // half away from zero
    ASSERT_EQ(rounding_divide_by_pot(x, e), std::int32_t(expected)) << x << " " << e;
  }
  EXPECT_EQ(rounding_divide_by_pot(5, 1), 3);
  EXPECT_EQ(rounding_divide_by_pot(-5, 1), -3);
  EXPECT_EQ(rounding_divide_by_pot(kMax, 31), 1);
  EXPECT_EQ(rounding_divide_by_pot(kMin, 31), -1);
}

// The whole requantisation is within one step of the real product: the Q31
// product rounds (0.5 of its unit, 2^shift output steps) and the shift rounds
// again (0.5 of an output step).
TEST(Requant, RequantizeIsCloseToRealArithmetic) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> log2m(-20.0, 4.0);
  std::uniform_int_distribution<std::int32_t> acc(-(1 << 22), 1 << 22);
  for (int i = 0; i < 100000; ++i) {
    const double real = std::exp2(log2m(rng));
    const QuantizedMultiplier m = quantize_multiplier(real).value();
    const std::int32_t a = acc(rng);
    const double exact = double(a) * real;
    if (std::abs(exact) > 1e9) continue;
    const std::int32_t got = multiply_by_quantized_multiplier(a, m);
    const double bound = 0.5 + 0.5 * std::exp2(std::min(m.shift, 0)) + 1e-6 * std::abs(exact);
    ASSERT_LE(std::abs(double(got) - exact), bound) << a << " * " << real;
  }
  // Clamping and the zero point.
  const QuantizedMultiplier half = quantize_multiplier(0.5).value();
  EXPECT_EQ(requantize_u8(10, half, 100, 0, 255), 105);
  EXPECT_EQ(requantize_u8(-1000, half, 100, 0, 255), 0);
  EXPECT_EQ(requantize_u8(-1000, half, 100, 100, 255), 100);                              // fused ReLU
  EXPECT_EQ(requantize_u8(kMax, quantize_multiplier(1000.0).value(), 250, 0, 255), 255);  // saturating
  EXPECT_EQ(requantize_u8(kMin, quantize_multiplier(1000.0).value(), 250, 0, 255), 0);
}

TEST(Requant, MakeRequantChecksItsInputs) {
  const float scales[] = {0.01f, 0.02f, 0.0f};
  auto r = make_requant(0.1, scales, 0.05, 7, true);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->channels.size(), 3u);
  EXPECT_EQ(r->output_min, 7);
  EXPECT_EQ(r->channels[2].multiplier, 0);
  EXPECT_TRUE(check_requant(*r, 3).ok());
  EXPECT_FALSE(check_requant(*r, 4).ok());
  EXPECT_FALSE(make_requant(0.0, scales, 0.05, 7, true).ok());
  EXPECT_FALSE(make_requant(0.1, scales, -1.0, 7, true).ok());
  EXPECT_FALSE(make_requant(0.1, scales, 0.05, 256, true).ok());
  const float bad[] = {NAN};
  EXPECT_FALSE(make_requant(0.1, bad, 0.05, 7, false).ok());
  Requant wrong = *r;
  wrong.output_min = 200;
  wrong.output_max = 100;
  EXPECT_FALSE(check_requant(wrong, 3).ok());
}

}  // namespace
}  // namespace sparseface
