// The residual add's arithmetic (elementwise.h) on AVX-512: the one
// definition, shared by the standalone add (add_avx512_vnni.cpp) and the
// convolution epilogue that fuses it (conv_avx512_vnni.cpp). Internal
// linkage, as requant_avx512.h.
#pragma once

#include <immintrin.h>

#include "nn/kernels/elementwise.h"

namespace sparseface::avx512 {
namespace {

struct AddLanes {
  __m512i multipliers;  // every 32-bit lane (b_multiplier << 16) | a_multiplier: one vpmaddwd pair
  __m512i offset;
  __m128i shift;
  __m512i out_min, out_max;      // 32-bit lanes (add_codes)
  __m512i min_bytes, max_bytes;  // 8-bit lanes (add_bytes)
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {_mm512_set1_epi32(std::int32_t(std::uint32_t(p.b_multiplier) << 16 | std::uint32_t(p.a_multiplier))),
          _mm512_set1_epi32(p.offset),
          _mm_cvtsi32_si128(p.shift),
          _mm512_set1_epi32(p.output_min),
          _mm512_set1_epi32(p.output_max),
          _mm512_set1_epi8(char(p.output_min)),
          _mm512_set1_epi8(char(p.output_max))};
}

// pairs: 32-bit lanes (qb << 16) | qa; the sum before the clamp.
inline __m512i add_pairs(__m512i pairs, const AddLanes& l) {
  return _mm512_sra_epi32(_mm512_add_epi32(_mm512_madd_epi16(pairs, l.multipliers), l.offset), l.shift);
}

// qa, qb: 16 codes as int32 lanes in [0, 255]; the sum's codes as int32
// lanes in [output_min, output_max].
inline __m512i add_codes(__m512i qa, __m512i qb, const AddLanes& l) {
  const __m512i sum = add_pairs(_mm512_or_si512(qa, _mm512_slli_epi32(qb, 16)), l);
  return _mm512_min_epi32(_mm512_max_epi32(sum, l.out_min), l.out_max);
}

// 64 bytes of each input, 64 bytes out. The unpacks and packs all work
// within 128-bit lanes, so the bytes come back in their order; the packs'
// saturation to [0, 255] and then the byte clamp equal the reference's clamp.
inline __m512i add_bytes(__m512i a, __m512i b, const AddLanes& l) {
  const __m512i zero = _mm512_setzero_si512();
  const __m512i a_lo = _mm512_unpacklo_epi8(a, zero), a_hi = _mm512_unpackhi_epi8(a, zero);
  const __m512i b_lo = _mm512_unpacklo_epi8(b, zero), b_hi = _mm512_unpackhi_epi8(b, zero);
  const __m512i s0 = add_pairs(_mm512_unpacklo_epi16(a_lo, b_lo), l);
  const __m512i s1 = add_pairs(_mm512_unpackhi_epi16(a_lo, b_lo), l);
  const __m512i s2 = add_pairs(_mm512_unpacklo_epi16(a_hi, b_hi), l);
  const __m512i s3 = add_pairs(_mm512_unpackhi_epi16(a_hi, b_hi), l);
  const __m512i bytes = _mm512_packus_epi16(_mm512_packs_epi32(s0, s1), _mm512_packs_epi32(s2, s3));
  return _mm512_min_epu8(_mm512_max_epu8(bytes, l.min_bytes), l.max_bytes);
}

}  // namespace
}  // namespace sparseface::avx512
