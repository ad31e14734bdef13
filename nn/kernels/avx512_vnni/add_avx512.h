// The residual add's arithmetic (TFLite quantized add, elementwise.h) on 16
// int32 lanes: the one AVX-512 definition, shared by the standalone add
// (add_avx512_vnni.cpp) and the convolution epilogue that fuses it
// (conv_avx512_vnni.cpp). Internal linkage, as requant_avx512.h.
#pragma once

#include <immintrin.h>

#include "nn/kernels/avx512_vnni/requant_avx512.h"
#include "nn/kernels/elementwise.h"

namespace sparseface::avx512 {
namespace {

struct AddLanes {
  __m512i a_zp, b_zp;
  RequantLanes a, b, out;
  RequantOutput o;
  __m512i a_hi, a_lo, b_hi, b_lo;  // the input multipliers split at bit 11 (input_side)
  bool in_left_shift;              // an input multiplier is >= 1 (never from make_add_params)
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {_mm512_set1_epi32(p.a_zero_point),
          _mm512_set1_epi32(p.b_zero_point),
          broadcast_lanes(p.a_multiplier.multiplier, p.a_multiplier.shift),
          broadcast_lanes(p.b_multiplier.multiplier, p.b_multiplier.shift),
          broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
          {_mm512_set1_epi32(p.output_zero_point), _mm512_set1_epi32(p.output_min), _mm512_set1_epi32(p.output_max)},
          _mm512_set1_epi32(p.a_multiplier.multiplier >> 11),
          _mm512_set1_epi32(p.a_multiplier.multiplier & 0x7ff),
          _mm512_set1_epi32(p.b_multiplier.multiplier >> 11),
          _mm512_set1_epi32(p.b_multiplier.multiplier & 0x7ff),
          p.a_multiplier.shift > 0 || p.b_multiplier.shift > 0};
}

// One input's MultiplyByQuantizedMultiplier((q - zp) << 20, m) for a
// multiplier without left shift: SRDHM(d * 2^20, m) = floor((d * m + 2^10) /
// 2^11) = d * m_hi + ((d * m_lo + 2^10) >> 11) with m = m_hi * 2^11 + m_lo,
// exactly (|d| <= 255: no product overflows; avx2/add_avx2.h has the
// derivation and its test hook), then the rounding right shift.
static_assert(AddParams::kLeftShift == 20, "input_side splits the multiplier at 31 - 20 bits");
inline __m512i input_side(__m512i q, __m512i zp, __m512i m_hi, __m512i m_lo, __m512i right) {
  const __m512i d = _mm512_sub_epi32(q, zp);
  const __m512i hi = _mm512_mullo_epi32(d, m_hi);
  const __m512i lo = _mm512_madd_epi16(d, m_lo);  // d's high s16 half times m_lo's, 0
  const __m512i x = _mm512_add_epi32(hi, _mm512_srai_epi32(_mm512_add_epi32(lo, _mm512_set1_epi32(1 << 10)), 11));
  return rounding_divide_by_pot(x, right);
}

// qa, qb: 16 codes as int32 lanes in [0, 255]; the sum's codes as int32
// lanes in [output_min, output_max].
// kInLeftShift: AddLanes::in_left_shift.
template <bool kInLeftShift>
inline __m512i add_codes(__m512i qa, __m512i qb, const AddLanes& l) {
  __m512i sum;
  if constexpr (kInLeftShift) {
    const __m512i a = _mm512_slli_epi32(_mm512_sub_epi32(qa, l.a_zp), AddParams::kLeftShift);
    const __m512i b = _mm512_slli_epi32(_mm512_sub_epi32(qb, l.b_zp), AddParams::kLeftShift);
    sum = _mm512_add_epi32(multiply_by_quantized_multiplier(a, l.a), multiply_by_quantized_multiplier(b, l.b));
  } else {
    sum = _mm512_add_epi32(input_side(qa, l.a_zp, l.a_hi, l.a_lo, l.a.right),
                           input_side(qb, l.b_zp, l.b_hi, l.b_lo, l.b.right));
  }
  return requantize<true>(sum, l.out, l.o);
}

}  // namespace
}  // namespace sparseface::avx512
