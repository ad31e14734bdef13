// The residual add's arithmetic (elementwise.h) on AVX2: the one definition,
// shared by the standalone add (add_avx2.cpp) and the ymm convolution
// epilogue that fuses it (conv_tile_avx2.h, for avx2_vnni and avx2_madd).
// Internal linkage, as requant_avx2.h: the files including it are built with
// different -m flags.
#pragma once

#include <immintrin.h>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/elementwise.h"

namespace sparseface::avx2 {
namespace {

struct AddLanes {
  __m256i multipliers;  // every 32-bit lane (b_multiplier << 16) | a_multiplier: one vpmaddwd pair
  __m256i offset;
  __m128i shift;
  RequantOutput o;  // zero point 0 (the offset holds it), the clamp
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {_mm256_set1_epi32(std::int32_t(std::uint32_t(p.b_multiplier) << 16 | std::uint32_t(p.a_multiplier))),
          _mm256_set1_epi32(p.offset), _mm_cvtsi32_si128(p.shift), make_output(0, p.output_min, p.output_max)};
}

// pairs: 32-bit lanes (qb << 16) | qa; the sum before the clamp.
inline __m256i add_pairs(__m256i pairs, const AddLanes& l) {
  return _mm256_sra_epi32(_mm256_add_epi32(_mm256_madd_epi16(pairs, l.multipliers), l.offset), l.shift);
}

// qa, qb: 8 codes as int32 lanes in [0, 255]; the sum as int32 lanes before
// the clamp (pack_bytes with AddLanes::o clamps).
inline __m256i add_sum(__m256i qa, __m256i qb, const AddLanes& l) {
  return add_pairs(_mm256_or_si256(qa, _mm256_slli_epi32(qb, 16)), l);
}

// 32 bytes of each input, 32 bytes out. The unpacks and packs all work
// within 128-bit lanes, so the bytes come back in their order; the packs'
// saturation to [0, 255] and then the byte clamp equal the reference's clamp.
inline __m256i add_bytes(__m256i a, __m256i b, const AddLanes& l) {
  const __m256i zero = _mm256_setzero_si256();
  const __m256i a_lo = _mm256_unpacklo_epi8(a, zero), a_hi = _mm256_unpackhi_epi8(a, zero);
  const __m256i b_lo = _mm256_unpacklo_epi8(b, zero), b_hi = _mm256_unpackhi_epi8(b, zero);
  const __m256i s0 = add_pairs(_mm256_unpacklo_epi16(a_lo, b_lo), l);
  const __m256i s1 = add_pairs(_mm256_unpackhi_epi16(a_lo, b_lo), l);
  const __m256i s2 = add_pairs(_mm256_unpacklo_epi16(a_hi, b_hi), l);
  const __m256i s3 = add_pairs(_mm256_unpackhi_epi16(a_hi, b_hi), l);
  const __m256i bytes = _mm256_packus_epi16(_mm256_packs_epi32(s0, s1), _mm256_packs_epi32(s2, s3));
  return _mm256_min_epu8(_mm256_max_epu8(bytes, l.o.min), l.o.max);
}

}  // namespace
}  // namespace sparseface::avx2
