// Eight int32 accumulators to eight uint8 with requant.h's arithmetic, lane
// for lane equal to requantize_u8(); AVX2 only (no masks, no 64-bit
// arithmetic shift: see srdhm), no VNNI. Compiled only into the ymm files:
// avx2/ (-mavx2 -mfma), avx2_madd/ (the same) and avx2_vnni/ (plus
// -mavxvnni).
//
// Everything per channel that does not depend on the accumulator (the odd
// lanes' multiplier, the rounding masks, the left shift's saturation bounds)
// is computed once into RequantLanes, and the zero point and clamp are done
// on four vectors at once after packing (pack_bytes): about 14 ops per
// vector instead of the 30 of the straight transcription (bench/README.md
// has what that saved).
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
  __m256i multiplier;      // Q31
  __m256i multiplier_odd;  // the odd lanes' multipliers in the even positions (vpmuldq reads those)
  __m256i right;           // right shift, [0, 31]
  __m256i round_mask;      // 2^right - 1
  __m256i half_mask;       // round_mask >> 1
  __m256i left;            // left shift, [0, 30]
  __m256i left_max;        // INT32_MAX >> left: above it x << left saturates
  __m256i left_min;        // INT32_MIN >> left: below it likewise
};

inline RequantLanes make_lanes(__m256i multiplier, __m256i right, __m256i left) {
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, right), one);
  return {multiplier,
          _mm256_srli_epi64(multiplier, 32),
          right,
          mask,
          _mm256_srli_epi32(mask, 1),
          left,
          _mm256_srav_epi32(_mm256_set1_epi32(INT32_MAX), left),
          _mm256_srav_epi32(_mm256_set1_epi32(INT32_MIN), left)};
}

inline RequantLanes broadcast_lanes(std::int32_t multiplier, std::int32_t shift) {
  return make_lanes(_mm256_set1_epi32(multiplier), _mm256_set1_epi32(shift < 0 ? -shift : 0),
                    _mm256_set1_epi32(shift > 0 ? shift : 0));
}

// The output side, as bytes and s16 for pack_bytes.
struct RequantOutput {
  __m256i zero_point;  // s16 lanes
  __m256i min, max;    // u8 lanes
};

inline RequantOutput make_output(std::int32_t zero_point, std::int32_t min, std::int32_t max) {
  return {_mm256_set1_epi16(std::int16_t(zero_point)), _mm256_set1_epi8(char(std::uint8_t(min))),
          _mm256_set1_epi8(char(std::uint8_t(max)))};
}

// SaturatingRoundingDoublingHighMul for multipliers in [0, 2^31): bits
// 31..62 of a*b + 2^30 (see the AVX-512 version). Doubling each 64-bit
// product (an add) moves those bits to 32..63, the high dword, which a
// shuffle (even lanes) or the blend (odd lanes) then picks: no shifts, which
// Zen 3 runs on fewer pipes than adds and shuffles (the residual add, three
// of these per 8 lanes, was bound by its shifts).
inline __m256i srdhm(__m256i a, const RequantLanes& q) {
  const __m256i nudge = _mm256_set1_epi64x(std::int64_t{1} << 30);
  __m256i even = _mm256_add_epi64(_mm256_mul_epi32(a, q.multiplier), nudge);
  __m256i odd = _mm256_add_epi64(_mm256_mul_epi32(_mm256_shuffle_epi32(a, 0xF5), q.multiplier_odd), nudge);
  even = _mm256_add_epi64(even, even);
  odd = _mm256_add_epi64(odd, odd);
  return _mm256_blend_epi32(_mm256_shuffle_epi32(even, 0xF5), odd, 0xAA);
}

inline __m256i rounding_divide_by_pot(__m256i x, const RequantLanes& q) {
  const __m256i remainder = _mm256_and_si256(x, q.round_mask);
  // half_mask + 1 where x < 0 (cmpgt gives -1 there).
  const __m256i threshold = _mm256_sub_epi32(q.half_mask, _mm256_cmpgt_epi32(_mm256_setzero_si256(), x));
  const __m256i shifted = _mm256_srav_epi32(x, q.right);
  // cmpgt gives -1 where the remainder passes the threshold: subtract it.
  return _mm256_sub_epi32(shifted, _mm256_cmpgt_epi32(remainder, threshold));
}

inline __m256i saturating_left_shift(__m256i x, const RequantLanes& q) {
  const __m256i over = _mm256_cmpgt_epi32(x, q.left_max);
  const __m256i shifted = _mm256_sllv_epi32(_mm256_max_epi32(x, q.left_min), q.left);
  return _mm256_blendv_epi8(shifted, _mm256_set1_epi32(INT32_MAX), over);
}

// MultiplyByQuantizedMultiplier; kLeftShifts false skips the left shift
// (every lane's is 0).
template <bool kLeftShifts>
inline __m256i multiply_by_quantized_multiplier(__m256i x, const RequantLanes& q) {
  if constexpr (kLeftShifts) x = saturating_left_shift(x, q);
  return rounding_divide_by_pot(srdhm(x, q), q);
}

// Four vectors of scaled int32 lanes (multiply_by_quantized_multiplier's
// output) to 32 bytes v0[0..7] v1[0..7] v2[0..7] v3[0..7], each
// clamp(zero_point + v, min, max). Exact: the s16 saturations only move a
// lane that is outside [-32768, 32767] to a value on the same side of
// [0, 255], which the unsigned saturation and the clamp then map as the
// int64 sum would be (zero point, min and max all lie in [0, 255]).
inline __m256i pack_bytes(__m256i v0, __m256i v1, __m256i v2, __m256i v3, const RequantOutput& o) {
  const __m256i s01 = _mm256_adds_epi16(_mm256_packs_epi32(v0, v1), o.zero_point);
  const __m256i s23 = _mm256_adds_epi16(_mm256_packs_epi32(v2, v3), o.zero_point);
  // Per 128-bit half: dwords v0 v1 v2 v3 (lanes 0..3 low, 4..7 high).
  const __m256i b =
      _mm256_permutevar8x32_epi32(_mm256_packus_epi16(s01, s23), _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
  return _mm256_min_epu8(_mm256_max_epu8(b, o.min), o.max);
}

// M (1..4) vectors of accumulators to M * 8 bytes in the low bytes of the
// result (the rest repeats lanes; the caller stores M * 8 or fewer).
template <int M, bool kLeftShifts>
inline __m256i requantize_bytes(const __m256i (&acc)[M], const RequantLanes (&q)[M], const RequantOutput& o) {
  static_assert(M >= 1 && M <= 4);
  __m256i v[4];
  for (int m = 0; m < M; ++m) v[m] = multiply_by_quantized_multiplier<kLeftShifts>(acc[m], q[m]);
  if constexpr (M <= 2) {
    const __m256i second = M == 2 ? v[1] : v[0];
    return pack_bytes(v[0], second, v[0], second, o);
  } else {
    return pack_bytes(v[0], v[1], v[2], M == 4 ? v[3] : v[2], o);
  }
}

}  // namespace
}  // namespace sparseface::avx2
