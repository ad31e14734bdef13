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
  const __m512i odd = _mm512_add_epi64(_mm512_mul_epi32(_mm512_srli_epi64(a, 32), _mm512_srli_epi64(b, 32)), nudge);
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

// The convolutions' requantisation in fewer instructions, still lane for
// lane equal to requantize_u8(). With t = SRDHM(a, M) = floor((a*M + 2^30) /
// 2^31) and RoundingDivideByPOT(t, r) = floor((t + 2^(r-1) - [t < 0]) / 2^r)
// (r >= 1), the nested floors fold into one 64-bit rounding shift:
//   out = floor((a*M + C - [a*M < 0] * S) / 2^(31 + r)),
//   C = 2^30 + 2^(30 + r), S = 2^31   (r >= 1);   C = 2^30, S = 0   (r = 0)
// ([a*M < 0] may replace [t < 0]: they differ only where t = 0, and both give
// 0 there). |a*M| < 2^62 and C < 2^62, so nothing overflows; the result fits
// int32. Per 16 channels the packer stores the vectors below.
struct FusedRequantLanes {
  __m512i multiplier;                 // M, even lanes used by mul_epi32
  __m512i multiplier_odd;             // M of the odd lanes, moved to the even halves
  __m512i add_even, add_odd;          // C, as 8 int64
  __m512i add_neg_even, add_neg_odd;  // C - S
  __m512i shift_even, shift_odd;      // 31 + r, as 8 int64
  __m512i left;                       // left shift, [0, 30]
};
constexpr int kFusedVectors = 9;  // zmm per 16 channels in the packed table

template <bool kLeftShifts>
inline __m512i requantize_fused(__m512i acc, const FusedRequantLanes& q, const RequantOutput& o) {
  if constexpr (kLeftShifts) acc = saturating_left_shift(acc, q.left);
  const __m512i pe = _mm512_mul_epi32(acc, q.multiplier);
  const __m512i po = _mm512_mul_epi32(_mm512_srli_epi64(acc, 32), q.multiplier_odd);
  const __m512i zero = _mm512_setzero_si512();
  const __m512i ae = _mm512_mask_blend_epi64(_mm512_cmplt_epi64_mask(pe, zero), q.add_even, q.add_neg_even);
  const __m512i ao = _mm512_mask_blend_epi64(_mm512_cmplt_epi64_mask(po, zero), q.add_odd, q.add_neg_odd);
  const __m512i re = _mm512_srav_epi64(_mm512_add_epi64(pe, ae), q.shift_even);
  const __m512i ro = _mm512_srav_epi64(_mm512_add_epi64(po, ao), q.shift_odd);
  __m512i v = _mm512_mask_blend_epi32(__mmask16(0xAAAA), re, _mm512_slli_epi64(ro, 32));
  // Capping v at 512 changes no result (zp, min, max lie in [0, 255]) and
  // keeps the zero-point add from overflowing; v > -2^31 already.
  v = _mm512_add_epi32(_mm512_min_epi32(v, _mm512_set1_epi32(512)), o.zero_point);
  return _mm512_min_epi32(_mm512_max_epi32(v, o.min), o.max);
}

// Fills the packed table for channels [oc0, oc0 + 16) from (M, shift) pairs.
inline void fill_fused_lanes(const std::int32_t* multiplier, const std::int32_t* shift, std::int32_t* table) {
  auto* t64 = reinterpret_cast<std::int64_t*>(table);
  for (int lane = 0; lane < 16; ++lane) table[lane] = multiplier[lane];
  for (int i = 0; i < 8; ++i) {
    table[16 + 2 * i] = multiplier[2 * i + 1];
    table[16 + 2 * i + 1] = 0;
    for (int half = 0; half < 2; ++half) {
      const int lane = 2 * i + half;
      const int r = shift[lane] < 0 ? -shift[lane] : 0;
      const std::int64_t c = (std::int64_t{1} << 30) + (r >= 1 ? std::int64_t{1} << (30 + r) : 0);
      const std::int64_t sgn = r >= 1 ? std::int64_t{1} << 31 : 0;
      t64[(2 + half) * 8 + i] = c;        // add_even / add_odd at vectors 2, 3
      t64[(4 + half) * 8 + i] = c - sgn;  // add_neg_even / add_neg_odd at 4, 5
      t64[(6 + half) * 8 + i] = 31 + r;   // shift_even / shift_odd at 6, 7
    }
  }
  for (int lane = 0; lane < 16; ++lane) table[8 * 16 + lane] = shift[lane] > 0 ? shift[lane] : 0;
}

inline FusedRequantLanes load_fused_lanes(const std::int32_t* table) {
  auto v = [&](int i) { return _mm512_load_si512(table + 16 * i); };
  return {v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8)};
}

}  // namespace sparseface::avx512
