// Six byte planes to pixels x 6 (DRNet's input), 16 pixels a step, equal to
// interleave_u8_scalar: the six planes and two zero planes go through the
// three unpack stages of an 8 x 16 byte transpose, leaving each pixel's six
// bytes and two zeros in 8, and a shuffle packs two pixels into 12 bytes.
// The scalar loop was a large part of the network's work outside its
// layers (bench/README.md, "After the driver work"). (SSSE3 shuffles; built
// in avx2/.)
#include <immintrin.h>

#include <cstring>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {

void interleave6_u8_avx2(const std::uint8_t* planar, std::size_t pixels, std::uint8_t* hwc) {
  auto load = [&](std::size_t c, std::size_t p) {
    return _mm_loadu_si128(reinterpret_cast<const __m128i*>(planar + c * pixels + p));
  };
  const __m128i zero = _mm_setzero_si128();
  // Bytes 0-5 and 8-13: two pixels' channels; the last four are don't-care.
  const __m128i pack = _mm_setr_epi8(0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13, -1, -1, -1, -1);
  std::size_t p = 0;
  // Each 16-byte store writes 4 bytes past its 12, which the next store
  // overwrites: the loop stops while a pixel (6 bytes) is still to come.
  for (; p + 16 < pixels; p += 16) {
    const __m128i c0 = load(0, p), c1 = load(1, p), c2 = load(2, p), c3 = load(3, p), c4 = load(4, p), c5 = load(5, p);
    const __m128i a_lo = _mm_unpacklo_epi8(c0, c1), a_hi = _mm_unpackhi_epi8(c0, c1);  // (c0 c1) pairs
    const __m128i b_lo = _mm_unpacklo_epi8(c2, c3), b_hi = _mm_unpackhi_epi8(c2, c3);
    const __m128i d_lo = _mm_unpacklo_epi8(c4, c5), d_hi = _mm_unpackhi_epi8(c4, c5);
    const __m128i ab[4] = {_mm_unpacklo_epi16(a_lo, b_lo), _mm_unpackhi_epi16(a_lo, b_lo),
                           _mm_unpacklo_epi16(a_hi, b_hi), _mm_unpackhi_epi16(a_hi, b_hi)};  // c0..c3
    const __m128i dz[4] = {_mm_unpacklo_epi16(d_lo, zero), _mm_unpackhi_epi16(d_lo, zero),
                           _mm_unpacklo_epi16(d_hi, zero), _mm_unpackhi_epi16(d_hi, zero)};  // c4 c5 0 0
    std::uint8_t* o = hwc + p * 6;
    for (int k = 0; k < 4; ++k) {  // pixels 4k .. 4k + 3
      const __m128i two0 = _mm_unpacklo_epi32(ab[k], dz[k]), two1 = _mm_unpackhi_epi32(ab[k], dz[k]);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(o + 24 * k), _mm_shuffle_epi8(two0, pack));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(o + 24 * k + 12), _mm_shuffle_epi8(two1, pack));
    }
  }
  for (; p < pixels; ++p)
    for (std::size_t c = 0; c < 6; ++c) hwc[p * 6 + c] = planar[c * pixels + p];
}

}  // namespace sparseface
