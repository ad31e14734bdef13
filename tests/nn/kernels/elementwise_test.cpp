// Residual add, max pooling and global average pooling: the reference
// against independent formulas, and every available Isa against the
// reference.
#include "nn/kernels/elementwise.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "nn/kernels/elementwise_kernels.h"
#include "nn/kernels/isa.h"

namespace sparseface {
namespace {

std::vector<std::uint8_t> random_bytes(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& x : v) x = std::uint8_t(rng());
  return v;
}

// The add's definition (elementwise.h) in int64 arithmetic, from the
// scales rather than from make_add_params' fields: the multipliers at the
// parameters' shift, the zero points outside the sum.
std::uint8_t independent_add(int qa, int qb, double sa, int za, double sb, int zb, double so, int zo, bool relu,
                             int shift) {
  const std::int64_t ma = std::llround(std::ldexp(sa / so, shift)), mb = std::llround(std::ldexp(sb / so, shift));
  const std::int64_t num = (qa - za) * ma + (qb - zb) * mb + (std::int64_t(zo) << shift);
  // floor((num + 2^(shift-1)) / 2^shift): round half up.
  const std::int64_t half = shift > 0 ? std::int64_t{1} << (shift - 1) : 0;
  const std::int64_t d = std::int64_t{1} << shift;
  const std::int64_t t = num + half;
  const std::int64_t o = t >= 0 ? t / d : -((-t + d - 1) / d);
  return std::uint8_t(std::clamp<std::int64_t>(o, relu ? zo : 0, 255));
}

TEST(AddU8, ReferenceMatchesIndependentFormulaAndRealArithmetic) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> log_scale(-6.0, 0.0);
  int shift_checks = 0;
  for (int trial = 0; trial < 400; ++trial) {
    // Output scales from 1/8 to 4 times the inputs': the networks' range.
    const double sa = std::exp2(log_scale(rng)), sb = std::exp2(log_scale(rng));
    const double so = std::max(sa, sb) * std::exp2(-3.0 + 5.0 * double(rng() % 1000) / 1000.0);
    const int za = int(rng() % 256), zb = int(rng() % 256), zo = int(rng() % 256);
    const bool relu = trial % 2 == 1;
    auto p = make_add_params(sa, za, sb, zb, so, zo, relu);
    ASSERT_TRUE(p.ok());
    // The shift is the largest that keeps both multipliers within 15 bits.
    ASSERT_LE(std::max(p->a_multiplier, p->b_multiplier), AddParams::kMaxMultiplier);
    if (p->shift < AddParams::kMaxShift) {
      ++shift_checks;
      ASSERT_GT(
          std::max(std::llround(std::ldexp(sa / so, p->shift + 1)), std::llround(std::ldexp(sb / so, p->shift + 1))),
          AddParams::kMaxMultiplier);
    }
    const std::size_t n = 1 + rng() % 300;
    const auto a = random_bytes(n, rng()), b = random_bytes(n, rng());
    std::vector<std::uint8_t> out(n);
    add_u8(Isa::scalar, *p, a.data(), b.data(), out.data(), n);
    // The multipliers' rounding: at most 255 * 2^-(shift+1) steps per input.
    const double slack = 0.5 + 2.0 * 255.0 * std::ldexp(0.5, -p->shift) + 1e-9;
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(out[i], independent_add(a[i], b[i], sa, za, sb, zb, so, zo, relu, p->shift));
      const double real = (sa * (a[i] - za) + sb * (b[i] - zb)) / so + zo;
      const double clamped = std::clamp(real, relu ? double(zo) : 0.0, 255.0);
      ASSERT_LE(std::abs(out[i] - clamped), slack) << real << ", shift " << p->shift;
    }
  }
  EXPECT_GT(shift_checks, 300);
  EXPECT_FALSE(make_add_params(0.0, 0, 1.0, 0, 1.0, 0, false).ok());
  EXPECT_FALSE(make_add_params(1.0, 300, 1.0, 0, 1.0, 0, false).ok());
  EXPECT_FALSE(make_add_params(40000.0, 0, 1.0, 0, 1.0, 0, false).ok());  // no 15-bit multiplier at shift 0
  EXPECT_TRUE(make_add_params(30000.0, 0, 1.0, 0, 1.0, 0, false).ok());
}

// Parameters at the arithmetic's edges: the largest multipliers (shift 0
// and the largest shift), zero points at 0 and 255, clamps on both sides.
std::vector<AddParams> edge_add_params(std::mt19937_64& rng) {
  std::vector<AddParams> out;
  for (double ratio : {30000.0, 127.9, 1.0, 0.37, 1.0 / 4096.0}) {
    for (int zp : {0, 255, int(rng() % 256)}) {
      out.push_back(make_add_params(ratio, zp, 0.5 * ratio, 255 - zp, 1.0, int(rng() % 256), zp == 255).value());
    }
  }
  return out;
}

TEST(AddU8, EveryIsaEqualsScalar) {
  std::mt19937_64 rng(12);
  std::vector<AddParams> cases = edge_add_params(rng);
  for (int trial = 0; trial < 100; ++trial) {
    cases.push_back(make_add_params(0.01 + 0.1 * (rng() % 100) / 100.0, int(rng() % 256),
                                    0.01 + 0.1 * (rng() % 100) / 100.0, int(rng() % 256),
                                    0.002 + 0.2 * (rng() % 100) / 100.0, int(rng() % 256), trial % 3 == 0)
                        .value());
  }
  for (const AddParams& p : cases) {
    // Lengths across the vector widths (16, 32, 64) and their tails.
    const std::size_t n = rng() % 1000;
    const auto a = random_bytes(n, rng()), b = random_bytes(n, rng());
    std::vector<std::uint8_t> expected(n);
    add_u8(Isa::scalar, p, a.data(), b.data(), expected.data(), n);
    for (Isa isa : available_isas()) {
      SCOPED_TRACE(to_string(isa));
      std::vector<std::uint8_t> out(n, 0x5A);
      add_u8(isa, p, a.data(), b.data(), out.data(), n);
      ASSERT_EQ(out, expected) << "n = " << n << ", shift " << p.shift;
      // In place, as the runtime does for a residual block.
      std::vector<std::uint8_t> in_place = a;
      add_u8(isa, p, in_place.data(), b.data(), in_place.data(), n);
      ASSERT_EQ(in_place, expected);
    }
  }
}

// Every (a, b) byte pair, at the edge parameters and random ones, against
// the scalar add; and the swapped parameters on swapped inputs.
TEST(AddU8, EveryIsaEqualsScalarOnEveryBytePair) {
  std::vector<std::uint8_t> a(256 * 256), b(256 * 256);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = std::uint8_t(i >> 8);
    b[i] = std::uint8_t(i & 255);
  }
  std::mt19937_64 rng(41);
  std::vector<AddParams> cases = edge_add_params(rng);
  for (int trial = 0; trial < 3; ++trial) {
    cases.push_back(make_add_params(0.02 + 0.05 * trial, int(rng() % 256), 0.03, int(rng() % 256), 0.05 + 0.02 * trial,
                                    int(rng() % 256), trial == 1)
                        .value());
  }
  for (const AddParams& p : cases) {
    std::vector<std::uint8_t> expected(a.size());
    add_u8(Isa::scalar, p, a.data(), b.data(), expected.data(), a.size());
    for (Isa isa : available_isas()) {
      SCOPED_TRACE(to_string(isa));
      std::vector<std::uint8_t> out(a.size());
      add_u8(isa, p, a.data(), b.data(), out.data(), a.size());
      ASSERT_EQ(out, expected) << "shift " << p.shift;
      add_u8(isa, swap_add_inputs(p), b.data(), a.data(), out.data(), a.size());
      ASSERT_EQ(out, expected) << "swapped, shift " << p.shift;
    }
  }
}

TEST(QuantizeU8, RoundsHalfUpClampsAndEveryIsaEqualsScalar) {
  // The definition against the real value: nearest, ties up, clamped; NaN 0.
  EXPECT_EQ(quantize_u8_value(0.25f, 10.0f, 3.0f), 6);  // 5.5 rounds up
  EXPECT_EQ(quantize_u8_value(0.24f, 10.0f, 3.0f), 5);  // 5.4
  EXPECT_EQ(quantize_u8_value(-1.0f, 10.0f, 3.0f), 0);
  EXPECT_EQ(quantize_u8_value(30.0f, 10.0f, 3.0f), 255);
  EXPECT_EQ(quantize_u8_value(std::nanf(""), 10.0f, 3.0f), 0);
  EXPECT_EQ(quantize_u8_value(-INFINITY, 10.0f, 3.0f), 0);
  EXPECT_EQ(quantize_u8_value(INFINITY, 10.0f, 3.0f), 255);
  // 7-bit activations: the same rounding, the clamp at 127.
  EXPECT_EQ(quantize_u8_value(12.35f, 10.0f, 3.0f, 127), 127);  // 126.5 rounds up
  EXPECT_EQ(quantize_u8_value(12.34f, 10.0f, 3.0f, 127), 126);
  EXPECT_EQ(quantize_u8_value(30.0f, 10.0f, 3.0f, 127), 127);
  EXPECT_EQ(quantize_u8_value(INFINITY, 10.0f, 3.0f, 127), 127);
  std::mt19937_64 rng(31);
  std::normal_distribution<float> value(0.0f, 3.0f);
  for (int trial = 0; trial < 100; ++trial) {
    const std::uint8_t max_code = trial % 2 ? 127 : 255;
    const float inverse_scale = 10.0f + 60.0f * float(rng() % 1000) / 1000.0f;
    const float zero_point = float(rng() % (max_code + 1u));
    const std::size_t n = rng() % 700;
    std::vector<float> x(n);
    for (float& v : x) v = value(rng);
    // Values at exact halves and at the clamp edges too.
    for (std::size_t i = 0; i + 3 < n; i += 37) {
      x[i] = (float(rng() % (max_code + 1u)) + 0.5f - zero_point) / inverse_scale;
      x[i + 1] = (float(max_code) - zero_point) / inverse_scale;
      x[i + 2] = -zero_point / inverse_scale;
      x[i + 3] = std::nanf("");
    }
    std::vector<std::uint8_t> expected(n);
    quantize_u8(Isa::scalar, inverse_scale, zero_point, x.data(), expected.data(), n, max_code);
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isnan(x[i])) continue;
      const double real = std::clamp(double(x[i] * inverse_scale) + double(zero_point), 0.0, double(max_code));
      ASSERT_LE(std::abs(double(expected[i]) - real), 0.5 + 1e-3) << x[i];
    }
    for (Isa isa : available_isas()) {
      SCOPED_TRACE(to_string(isa));
      std::vector<std::uint8_t> out(n, 0x5A);
      quantize_u8(isa, inverse_scale, zero_point, x.data(), out.data(), n, max_code);
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(out[i], expected[i]) << "n = " << n << ", i = " << i << ", x = " << x[i] << ", max code "
                                       << int(max_code);
      }
    }
  }
}

// Planes to HWC: the scalar path against the definition, every path against
// the scalar one, for counts around the 16-pixel steps (the AVX2 six-plane
// path stores 4 bytes past each 12; the output buffer is exact-sized here, so
// a store past its end shows under ASan).
TEST(InterleaveU8, EveryIsaEqualsTheDefinition) {
  std::mt19937_64 rng(47);
  for (std::size_t channels : {std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{5}, std::size_t{6}}) {
    for (std::size_t pixels : {std::size_t{0}, std::size_t{1}, std::size_t{15}, std::size_t{16}, std::size_t{17},
                               std::size_t{32}, std::size_t{33}, std::size_t{4096}, std::size_t{4097}}) {
      const std::vector<std::uint8_t> planar = random_bytes(pixels * channels, rng());
      std::vector<std::uint8_t> want(pixels * channels);
      for (std::size_t p = 0; p < pixels; ++p)
        for (std::size_t c = 0; c < channels; ++c) want[p * channels + c] = planar[c * pixels + p];
      for (Isa isa : available_isas()) {
        SCOPED_TRACE(to_string(isa));
        std::vector<std::uint8_t> got(pixels * channels, 0x5A);
        interleave_u8(isa, planar.data(), pixels, channels, got.data());
        ASSERT_EQ(got, want) << channels << " channels, " << pixels << " pixels";
      }
    }
  }
}

TEST(MaxPoolU8, MatchesBruteForceOverShapes) {
  std::uint64_t seed = 20;
  for (int k : {1, 2, 3}) {
    for (int stride : {1, 2}) {
      for (int pad = 0; pad < k; ++pad) {
        for (int c : {1, 3, 15, 16, 17, 31, 32, 33, 48, 64, 100}) {
          PoolShape s;
          s.in_h = 5 + int(seed % 4);
          s.in_w = 4 + int(seed % 5);
          s.channels = c;
          s.kernel_h = s.kernel_w = k;
          s.stride_h = s.stride_w = stride;
          s.pad_top = s.pad_left = pad;
          s.pad_bottom = s.pad_right = std::max(0, pad - int(seed % 2));
          ASSERT_TRUE(check_pool_shape(s).ok());
          const auto in = random_bytes(std::size_t(s.in_h) * s.in_w * c, seed++);
          std::vector<std::uint8_t> expected(std::size_t(s.out_h()) * s.out_w() * c);
          for (int oy = 0; oy < s.out_h(); ++oy)
            for (int ox = 0; ox < s.out_w(); ++ox)
              for (int ch = 0; ch < c; ++ch) {
                int best = -1;
                for (int ky = 0; ky < k; ++ky)
                  for (int kx = 0; kx < k; ++kx) {
                    const int y = oy * stride - pad + ky, x = ox * stride - pad + kx;
                    if (y < 0 || x < 0 || y >= s.in_h || x >= s.in_w) continue;
                    best = std::max(best, int(in[(std::size_t(y) * s.in_w + x) * c + ch]));
                  }
                ASSERT_GE(best, 0);
                expected[(std::size_t(oy) * s.out_w() + ox) * c + ch] = std::uint8_t(best);
              }
          for (Isa isa : available_isas()) {
            std::vector<std::uint8_t> out(expected.size());
            maxpool_u8(isa, s, in.data(), out.data());
            ASSERT_EQ(out, expected) << to_string(isa) << " k" << k << " s" << stride << " p" << pad;
          }
        }
      }
    }
  }
  PoolShape bad;
  bad.kernel_h = bad.kernel_w = 3;
  bad.in_h = bad.in_w = 4;
  bad.channels = 2;
  bad.pad_top = 3;
  EXPECT_FALSE(check_pool_shape(bad).ok());
}

// Exact when the scales agree (the mean rounded half away from zero);
// otherwise within half a step of the real mean (one rounding).
TEST(GlobalAvgPoolU8, MatchesTheMeanWithinOneStepAndExactlyWhenScalesAgree) {
  std::mt19937_64 rng(30);
  for (int trial = 0; trial < 60; ++trial) {
    const bool same = trial % 2 == 0;
    // Channel counts on both sides of the SIMD kernels' 8-, 16- and 32-wide steps.
    const int pixels = 1 + int(rng() % 200), channels = 1 + int(rng() % 150);
    const int zi = int(rng() % 256), zo = int(rng() % 256);
    const double si = 0.02, so = same ? 0.02 : 0.005 + 0.05 * double(rng() % 100) / 100.0;
    auto p = make_global_avgpool_params(pixels, channels, si, zi, so, same ? zi : zo);
    ASSERT_TRUE(p.ok());
    const auto in = random_bytes(std::size_t(pixels) * channels, rng());
    std::vector<std::uint8_t> out(static_cast<std::size_t>(channels));
    global_avgpool_u8(Isa::scalar, *p, in.data(), out.data());
    for (int ch = 0; ch < channels; ++ch) {
      std::int64_t sum = 0;
      for (int i = 0; i < pixels; ++i) sum += in[std::size_t(i) * channels + ch] - zi;
      if (same) {
        // One scale: out = zp + the mean rounded half away from zero.
        const std::int64_t mag = (2 * std::llabs(sum) + pixels) / (2 * pixels);
        const std::int64_t mean = sum < 0 ? -mag : mag;
        ASSERT_EQ(out[std::size_t(ch)], std::clamp<std::int64_t>(zi + mean, 0, 255)) << sum << "/" << pixels;
      } else {
        const double real = std::clamp(si * double(sum) / pixels / so + zo, 0.0, 255.0);
        ASSERT_LE(std::abs(out[std::size_t(ch)] - real), 0.5 + 1e-6);
      }
    }
    for (Isa isa : available_isas()) {
      std::vector<std::uint8_t> got(out.size());
      global_avgpool_u8(isa, *p, in.data(), got.data());
      ASSERT_EQ(got, out) << to_string(isa);
    }
  }
  EXPECT_FALSE(make_global_avgpool_params(0, 4, 1.0, 0, 1.0, 0).ok());
  EXPECT_FALSE(make_global_avgpool_params(4, 4, 1.0, -1, 1.0, 0).ok());
}

// The SIMD kernels finish each channel with a 64-bit division where the
// reference divides in 128 bits: equal over the whole range of the scale
// ratio's shift ([-31, 30]), of pixel counts up to 2^20 and of the sums (all bytes
// 0, all 255, random), on every path.
TEST(GlobalAvgPoolU8, SimdRoundingEqualsTheReferenceOverEveryShift) {
  std::mt19937_64 rng(31);
  int checked_shifts = 0;
  for (int e = -31; e <= 30; ++e) {
    const double ratio = std::ldexp(1.0 + double(rng() % 1000) / 1000.0, e - 1);
    for (int pixels : {1, 3, 64, 1000, 1 << 20}) {
      // A million pixels (sums near 2^28) at every tenth shift only: the
      // debug build's sanitisers make these slow.
      if (pixels == 1 << 20 && e % 10 != 0) continue;
      const int channels = pixels == 1 << 20 ? 9 : 40;
      const auto p = make_global_avgpool_params(pixels, channels, ratio, int(rng() % 256), 1.0, int(rng() % 256));
      if (!p.ok()) continue;
      if (pixels == 64) ++checked_shifts;
      std::vector<std::uint8_t> in(std::size_t(pixels) * channels);
      for (int fill : {0, 255, -1}) {
        for (auto& v : in) v = std::uint8_t(fill >= 0 ? fill : int(rng()));
        std::vector<std::uint8_t> want(static_cast<std::size_t>(channels));
        global_avgpool_u8(Isa::scalar, *p, in.data(), want.data());
        for (Isa isa : available_isas()) {
          std::vector<std::uint8_t> got(want.size(), 0x5A);
          global_avgpool_u8(isa, *p, in.data(), got.data());
          ASSERT_EQ(got, want) << to_string(isa) << " ratio 2^" << e - 1 << " pixels " << pixels << " fill " << fill;
        }
      }
    }
  }
  EXPECT_GE(checked_shifts, 55);  // quantize_multiplier accepts nearly the whole range
}

}  // namespace
}  // namespace sparseface
