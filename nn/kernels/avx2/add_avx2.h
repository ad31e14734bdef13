// The residual add's arithmetic (TFLite quantized add, elementwise.h) on 8
// int32 lanes: the one AVX2 definition, shared by the standalone add
// (add_avx2.cpp) and the ymm convolution epilogue that fuses it
// (conv_tile_avx2.h, for avx2_vnni and avx2_madd). Internal linkage, as
// requant_avx2.h: the files including it are built with different -m flags.
#pragma once

#include <immintrin.h>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/elementwise.h"

namespace sparseface::avx2 {
namespace {

// One input's constants: its zero point, its multiplier split at bit 11
// (input_side) and its rounding lanes (also the 64-bit path's).
struct InputLanes {
  __m256i zp, m_hi, m_lo;
  RequantLanes lanes;
};

inline InputLanes make_input_lanes(std::int32_t zero_point, QuantizedMultiplier m) {
  return {_mm256_set1_epi32(zero_point), _mm256_set1_epi32(m.multiplier >> 11), _mm256_set1_epi32(m.multiplier & 0x7ff),
          broadcast_lanes(m.multiplier, m.shift)};
}

struct AddLanes {
  InputLanes a, b;
  RequantLanes out;
  RequantOutput o;
  bool in_left_shift;   // an input multiplier is >= 1 (never from make_add_params)
  bool out_left_shift;  // the output multiplier is >= 1
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {make_input_lanes(p.a_zero_point, p.a_multiplier),
          make_input_lanes(p.b_zero_point, p.b_multiplier),
          broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
          make_output(p.output_zero_point, p.output_min, p.output_max),
          p.a_multiplier.shift > 0 || p.b_multiplier.shift > 0,
          p.out_multiplier.shift > 0};
}

// One input's MultiplyByQuantizedMultiplier((q - zp) << 20, m) for a
// multiplier without left shift, in 32-bit lanes. SRDHM of d * 2^20 by m is
// floor((d * 2^20 * m + 2^30) / 2^31) (the AVX2 srdhm, equal to gemmlowp's)
// = floor((d * m + 2^10) / 2^11); with m = m_hi * 2^11 + m_lo, m_lo < 2^11,
// that is d * m_hi + ((d * m_lo + 2^10) >> 11), exactly: |d| <= 255, so
// d * m_hi < 2^28 and d * m_lo < 2^19 fit int32, and d * m_hi * 2^11 is a
// whole multiple of 2^11. Five ops where the 64-bit products took ten.
static_assert(AddParams::kLeftShift == 20, "input_side splits the multiplier at 31 - 20 bits");
inline __m256i input_side(__m256i q, const InputLanes& in) {
  const __m256i d = _mm256_sub_epi32(q, in.zp);
  const __m256i hi = _mm256_mullo_epi32(d, in.m_hi);
  // vpmaddwd: low half of d (d itself, |d| <= 255) times m_lo, plus d's
  // sign-extension half times m_lo's high half, which is 0.
  const __m256i lo = _mm256_madd_epi16(d, in.m_lo);
  const __m256i x = _mm256_add_epi32(hi, _mm256_srai_epi32(_mm256_add_epi32(lo, _mm256_set1_epi32(1 << 10)), 11));
  return rounding_divide_by_pot(x, in.lanes);
}

// qa, qb: 8 codes as int32 lanes in [0, 255]; the scaled sum
// MBQM(a' + b', out_multiplier) as int32, before the output's zero point and
// clamp (pack_bytes). kInLeftShift, kOutLeftShift: AddLanes' flags.
template <bool kInLeftShift, bool kOutLeftShift>
inline __m256i add_scaled(__m256i qa, __m256i qb, const AddLanes& l) {
  __m256i a, b;
  if constexpr (kInLeftShift) {
    a = multiply_by_quantized_multiplier<true>(_mm256_slli_epi32(_mm256_sub_epi32(qa, l.a.zp), AddParams::kLeftShift),
                                               l.a.lanes);
    b = multiply_by_quantized_multiplier<true>(_mm256_slli_epi32(_mm256_sub_epi32(qb, l.b.zp), AddParams::kLeftShift),
                                               l.b.lanes);
  } else {
    a = input_side(qa, l.a);
    b = input_side(qb, l.b);
  }
  return multiply_by_quantized_multiplier<kOutLeftShift>(_mm256_add_epi32(a, b), l.out);
}

}  // namespace
}  // namespace sparseface::avx2
