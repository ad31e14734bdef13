// Eight int32 accumulators to eight uint8 with requant.h's arithmetic, lane
// for lane equal to requantize_u8(); AVX2 only (no masks, no 64-bit
// arithmetic shift: see srdhm), no VNNI. Compiled only into the ymm files:
// avx2/ (-mavx2 -mfma), avx2_madd/ (the same) and avx2_vnni/ (plus
// -mavxvnni).
//
// Internal linkage: those files are built with different -m flags, so an
// out-of-line copy (-O0, or an inliner's choice) must stay in the file that
// made it; a shared inline symbol would let the linker hand the AVX-VNNI
// file's copy to the path for CPUs without AVX-VNNI.
#pragma once

#include <immintrin.h>

#include <cstdint>

namespace sparseface::avx2 {
namespace {

struct RequantLanes {
  __m256i multiplier;  // Q31
  __m256i right;       // right shift, [0, 31]
  __m256i left;        // left shift, [0, 30]
};

struct RequantOutput {
  __m256i zero_point, min, max;
};

// SaturatingRoundingDoublingHighMul for multipliers in [0, 2^31): bits
// 31..62 of a*b + 2^30 (see the AVX-512 version); logical shifts give them.
inline __m256i srdhm(__m256i a, __m256i b) {
  const __m256i nudge = _mm256_set1_epi64x(std::int64_t{1} << 30);
  const __m256i even = _mm256_add_epi64(_mm256_mul_epi32(a, b), nudge);
  const __m256i odd =
      _mm256_add_epi64(_mm256_mul_epi32(_mm256_srli_epi64(a, 32), _mm256_srli_epi64(b, 32)), nudge);
  return _mm256_blend_epi32(_mm256_srli_epi64(even, 31), _mm256_slli_epi64(odd, 1), 0xAA);
}

inline __m256i rounding_divide_by_pot(__m256i x, __m256i exponent) {
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, exponent), one);
  const __m256i remainder = _mm256_and_si256(x, mask);
  const __m256i threshold = _mm256_add_epi32(_mm256_srli_epi32(mask, 1), _mm256_srli_epi32(x, 31));
  const __m256i shifted = _mm256_srav_epi32(x, exponent);
  // cmpgt gives -1 where the remainder passes the threshold: subtract it.
  return _mm256_sub_epi32(shifted, _mm256_cmpgt_epi32(remainder, threshold));
}

inline __m256i saturating_left_shift(__m256i x, __m256i left) {
  const __m256i hi = _mm256_srav_epi32(_mm256_set1_epi32(INT32_MAX), left);
  const __m256i lo = _mm256_srav_epi32(_mm256_set1_epi32(INT32_MIN), left);
  const __m256i over = _mm256_cmpgt_epi32(x, hi);
  const __m256i shifted = _mm256_sllv_epi32(_mm256_max_epi32(x, lo), left);
  return _mm256_blendv_epi8(shifted, _mm256_set1_epi32(INT32_MAX), over);
}

inline __m256i multiply_by_quantized_multiplier(__m256i x, const RequantLanes& q) {
  return rounding_divide_by_pot(srdhm(saturating_left_shift(x, q.left), q.multiplier), q.right);
}

inline RequantLanes broadcast_lanes(std::int32_t multiplier, std::int32_t shift) {
  return {_mm256_set1_epi32(multiplier), _mm256_set1_epi32(shift < 0 ? -shift : 0),
          _mm256_set1_epi32(shift > 0 ? shift : 0)};
}

template <bool kLeftShifts>
inline __m256i requantize(__m256i acc, const RequantLanes& q, const RequantOutput& o) {
  if constexpr (kLeftShifts) acc = saturating_left_shift(acc, q.left);
  __m256i v = rounding_divide_by_pot(srdhm(acc, q.multiplier), q.right);
  v = _mm256_min_epi32(_mm256_max_epi32(v, _mm256_set1_epi32(-512)), _mm256_set1_epi32(512));
  v = _mm256_add_epi32(v, o.zero_point);
  return _mm256_min_epi32(_mm256_max_epi32(v, o.min), o.max);
}

// Eight int32 lanes already in [0, 255] to eight bytes (the saturating packs
// change nothing there).
inline std::uint64_t to_bytes(__m256i v) {
  const __m256i w = _mm256_packs_epi32(v, v);   // per 128-bit half: a0..a3 a0..a3
  const __m256i b = _mm256_packus_epi16(w, w);  // per half: a0..a3 x4
  const __m256i joined = _mm256_permutevar8x32_epi32(b, _mm256_setr_epi32(0, 4, 0, 4, 0, 4, 0, 4));
  return std::uint64_t(_mm_cvtsi128_si64(_mm256_castsi256_si128(joined)));
}

}  // namespace
}  // namespace sparseface::avx2
