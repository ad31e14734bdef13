// Four int32 accumulators to uint8 with requant.h's arithmetic, lane for
// lane equal to requantize_u8(). NEON has the gemmlowp primitives directly:
// vqrdmulhq_s32 is SaturatingRoundingDoublingHighMul, vqshlq_s32 the
// saturating left shift, and RoundingDivideByPOT is gemmlowp's
// fixup-and-rounding-shift (vrshlq rounds ties up; the fixup moves negative
// ties away from zero). Compiled only into the NEON files.
#pragma once

#include <arm_neon.h>

#include <cstdint>

namespace sparseface::neon {

struct RequantLanes {
  int32x4_t multiplier;  // Q31
  int32x4_t neg_right;   // minus the right shift, [-31, 0]
  int32x4_t left;        // left shift, [0, 30]
};

struct RequantOutput {
  int32x4_t zero_point, min, max;
};

inline int32x4_t rounding_divide_by_pot(int32x4_t x, int32x4_t neg_exponent) {
  const int32x4_t fixup = vshrq_n_s32(vandq_s32(x, neg_exponent), 31);
  return vrshlq_s32(vqaddq_s32(x, fixup), neg_exponent);
}

inline int32x4_t multiply_by_quantized_multiplier(int32x4_t x, const RequantLanes& q) {
  return rounding_divide_by_pot(vqrdmulhq_s32(vqshlq_s32(x, q.left), q.multiplier), q.neg_right);
}

inline RequantLanes broadcast_lanes(std::int32_t multiplier, std::int32_t shift) {
  return {vdupq_n_s32(multiplier), vdupq_n_s32(shift < 0 ? shift : 0), vdupq_n_s32(shift > 0 ? shift : 0)};
}

template <bool kLeftShifts>
inline int32x4_t requantize(int32x4_t acc, const RequantLanes& q, const RequantOutput& o) {
  if constexpr (kLeftShifts) acc = vqshlq_s32(acc, q.left);
  int32x4_t v = rounding_divide_by_pot(vqrdmulhq_s32(acc, q.multiplier), q.neg_right);
  v = vminq_s32(vmaxq_s32(v, vdupq_n_s32(-512)), vdupq_n_s32(512));
  v = vaddq_s32(v, o.zero_point);
  return vminq_s32(vmaxq_s32(v, o.min), o.max);
}

// Four lanes already in [0, 255] to four bytes.
inline std::uint32_t to_bytes(int32x4_t v) {
  const int16x4_t h = vqmovn_s32(v);
  const uint8x8_t b = vqmovun_s16(vcombine_s16(h, h));
  return vget_lane_u32(vreinterpret_u32_u8(b), 0);
}

}  // namespace sparseface::neon
