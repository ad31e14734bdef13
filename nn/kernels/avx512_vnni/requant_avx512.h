// Sixteen int32 accumulators to sixteen uint8 with requant.h's arithmetic,
// lane for lane equal to requantize_u8(). Per-lane multipliers and shifts
// (one output channel per lane); compiled only into the AVX-512 files.
#pragma once

#include <immintrin.h>

#include <cstdint>

namespace sparseface::avx512 {

struct RequantLanes {
  __m512i multiplier;  // Q31
  __m512i right;       // right shift, [0, 31]
  __m512i left;        // left shift, [0, 30]
};

struct RequantOutput {
  __m512i zero_point, min, max;
};

// SaturatingRoundingDoublingHighMul for multipliers in [0, 2^31): the
// gemmlowp nudge-and-truncate equals floor((a*b + 2^30) / 2^31), and bits
// 31..62 of a*b + 2^30 are that result (it fits 32 bits), so a logical shift
// of the 64-bit products suffices: >> 31 for the even lanes, << 1 (into the
// high half) for the odd ones.
inline __m512i srdhm(__m512i a, __m512i b) {
  const __m512i nudge = _mm512_set1_epi64(std::int64_t{1} << 30);
  const __m512i even = _mm512_add_epi64(_mm512_mul_epi32(a, b), nudge);
  const __m512i odd =
      _mm512_add_epi64(_mm512_mul_epi32(_mm512_srli_epi64(a, 32), _mm512_srli_epi64(b, 32)), nudge);
  return _mm512_mask_blend_epi32(__mmask16(0xAAAA), _mm512_srli_epi64(even, 31), _mm512_slli_epi64(odd, 1));
}

// RoundingDivideByPOT, per-lane exponent.
inline __m512i rounding_divide_by_pot(__m512i x, __m512i exponent) {
  const __m512i one = _mm512_set1_epi32(1);
  const __m512i mask = _mm512_sub_epi32(_mm512_sllv_epi32(one, exponent), one);
  const __m512i remainder = _mm512_and_si512(x, mask);
  const __m512i threshold = _mm512_add_epi32(_mm512_srli_epi32(mask, 1), _mm512_srli_epi32(x, 31));
  const __m512i shifted = _mm512_srav_epi32(x, exponent);
  return _mm512_mask_add_epi32(shifted, _mm512_cmpgt_epi32_mask(remainder, threshold), shifted, one);
}

// x * 2^left saturated, per lane.
inline __m512i saturating_left_shift(__m512i x, __m512i left) {
  const __m512i hi = _mm512_srav_epi32(_mm512_set1_epi32(INT32_MAX), left);
  const __m512i lo = _mm512_srav_epi32(_mm512_set1_epi32(INT32_MIN), left);
  const __mmask16 over = _mm512_cmpgt_epi32_mask(x, hi);
  const __m512i shifted = _mm512_sllv_epi32(_mm512_max_epi32(x, lo), left);
  return _mm512_mask_mov_epi32(shifted, over, _mm512_set1_epi32(INT32_MAX));
}

// multiply_by_quantized_multiplier (requant.h), lane by lane.
inline __m512i multiply_by_quantized_multiplier(__m512i x, const RequantLanes& q) {
  return rounding_divide_by_pot(srdhm(saturating_left_shift(x, q.left), q.multiplier), q.right);
}

inline RequantLanes broadcast_lanes(std::int32_t multiplier, std::int32_t shift) {
  return {_mm512_set1_epi32(multiplier), _mm512_set1_epi32(shift < 0 ? -shift : 0),
          _mm512_set1_epi32(shift > 0 ? shift : 0)};
}

// The scaled value plus the zero point, clamped: int32 lanes in [min, max].
template <bool kLeftShifts>
inline __m512i requantize(__m512i acc, const RequantLanes& q, const RequantOutput& o) {
  if constexpr (kLeftShifts) acc = saturating_left_shift(acc, q.left);
  __m512i v = rounding_divide_by_pot(srdhm(acc, q.multiplier), q.right);
  // Clamping v to +-512 first changes no result (zp, min and max lie in
  // [0, 255]) and keeps the zero-point add from overflowing.
  v = _mm512_min_epi32(_mm512_max_epi32(v, _mm512_set1_epi32(-512)), _mm512_set1_epi32(512));
  v = _mm512_add_epi32(v, o.zero_point);
  return _mm512_min_epi32(_mm512_max_epi32(v, o.min), o.max);
}

}  // namespace sparseface::avx512
