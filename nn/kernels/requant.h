// Requantisation of int32 accumulators to uint8 with TFLite/gemmlowp
// semantics, shared by every kernel and by the quantisation tool:
//   out = clamp(zp_out + RoundingDivideByPOT(SaturatingRoundingDoublingHighMul(
//                 acc << left_shift, multiplier), right_shift), out_min, out_max)
// where real_multiplier = multiplier * 2^(shift - 31), multiplier in
// [2^30, 2^31) (Q31), left_shift = max(shift, 0), right_shift = max(-shift, 0).
// The left shift saturates (TFLite leaves its overflow undefined; where it
// does not overflow the two agree). ReLU is fused by out_min = zp_out.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "common/result.h"

namespace sparseface {

struct QuantizedMultiplier {
  std::int32_t multiplier = 0;  // Q31, in [2^30, 2^31), or 0 for a zero multiplier
  std::int32_t shift = 0;       // power of two: > 0 left, < 0 right; in [-31, 30]
};

// The one helper that turns a real multiplier into (M0, shift) (frexp, as
// TFLite's QuantizeMultiplier). Multipliers below 2^-32 flush to zero (the
// output is then zp_out); negative, non-finite or >= 2^30 ones are errors.
Result<QuantizedMultiplier> quantize_multiplier(double real_multiplier);

// gemmlowp's SaturatingRoundingDoublingHighMul: round(a * b / 2^31), ties up,
// saturating the one overflowing case (a = b = INT32_MIN).
inline std::int32_t saturating_rounding_doubling_high_mul(std::int32_t a, std::int32_t b) {
  if (a == std::numeric_limits<std::int32_t>::min() && b == a) {
    return std::numeric_limits<std::int32_t>::max();
  }
  const std::int64_t ab = static_cast<std::int64_t>(a) * b;
  const std::int64_t nudge = ab >= 0 ? (1 << 30) : (1 - (1 << 30));
  return static_cast<std::int32_t>((ab + nudge) / (std::int64_t{1} << 31));
}

// gemmlowp's RoundingDivideByPOT: x / 2^exponent rounded half away from zero.
inline std::int32_t rounding_divide_by_pot(std::int32_t x, int exponent) {
  const std::int32_t mask = static_cast<std::int32_t>((std::int64_t{1} << exponent) - 1);
  const std::int32_t remainder = x & mask;
  const std::int32_t threshold = (mask >> 1) + (x < 0 ? 1 : 0);
  return (x >> exponent) + (remainder > threshold ? 1 : 0);
}

// x * 2^left, saturated to int32.
inline std::int32_t saturating_left_shift(std::int32_t x, int left) {
  const std::int64_t shifted = static_cast<std::int64_t>(x) * (std::int64_t{1} << left);
  if (shifted > std::numeric_limits<std::int32_t>::max()) return std::numeric_limits<std::int32_t>::max();
  if (shifted < std::numeric_limits<std::int32_t>::min()) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(shifted);
}

// acc * real_multiplier in fixed point (no zero point, no clamp).
inline std::int32_t multiply_by_quantized_multiplier(std::int32_t acc, QuantizedMultiplier m) {
  const int left = m.shift > 0 ? m.shift : 0;
  const int right = m.shift > 0 ? 0 : -m.shift;
  return rounding_divide_by_pot(saturating_rounding_doubling_high_mul(saturating_left_shift(acc, left), m.multiplier),
                                right);
}

// The whole requantisation of one accumulator to uint8.
inline std::uint8_t requantize_u8(std::int32_t acc, QuantizedMultiplier m, std::int32_t zero_point,
                                  std::int32_t out_min, std::int32_t out_max) {
  std::int64_t out = std::int64_t{zero_point} + multiply_by_quantized_multiplier(acc, m);
  if (out < out_min) out = out_min;
  if (out > out_max) out = out_max;
  return static_cast<std::uint8_t>(out);
}

// Per-output-channel requantisation of one convolution.
struct Requant {
  std::vector<QuantizedMultiplier> channels;  // one per output channel
  std::int32_t output_zero_point = 0;         // [0, 255]
  std::int32_t output_min = 0;                // zp_out for a fused ReLU
  std::int32_t output_max = 255;
};

// From the scales of the agreed scheme: channel c's real multiplier is
// input_scale * weight_scales[c] / output_scale.
Result<Requant> make_requant(double input_scale, std::span<const float> weight_scales, double output_scale,
                             std::int32_t output_zero_point, bool relu);

// out_min <= out_max within [0, 255], zero point within [0, 255], and one
// channel entry per output channel (when out_channels >= 0).
Status check_requant(const Requant& requant, int out_channels);

}  // namespace sparseface
