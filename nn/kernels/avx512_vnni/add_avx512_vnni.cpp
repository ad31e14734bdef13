// Residual add (TFLite quantized add) sixteen bytes at a time, equal to
// add_u8_scalar (the arithmetic: add_avx512.h); the tail uses masked loads
// and stores.
#include <immintrin.h>

#include "nn/kernels/avx512_vnni/add_avx512.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

template <bool kInLeftShift>
inline __m128i add16(__m128i qa, __m128i qb, const avx512::AddLanes& l) {
  return _mm512_cvtepi32_epi8(avx512::add_codes<kInLeftShift>(_mm512_cvtepu8_epi32(qa), _mm512_cvtepu8_epi32(qb), l));
}

template <bool kInLeftShift>
void add_lanes(const avx512::AddLanes& l, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
               std::size_t count) {
  std::size_t i = 0;
  for (; i + 16 <= count; i += 16) {
    const __m128i qa = _mm_loadu_si128(reinterpret_cast<const __m128i*>(a + i));
    const __m128i qb = _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), add16<kInLeftShift>(qa, qb, l));
  }
  if (i < count) {
    const __mmask16 mask = __mmask16((1u << (count - i)) - 1u);
    const __m128i qa = _mm_maskz_loadu_epi8(mask, a + i);
    const __m128i qb = _mm_maskz_loadu_epi8(mask, b + i);
    _mm_mask_storeu_epi8(out + i, mask, add16<kInLeftShift>(qa, qb, l));
  }
}

}  // namespace

void add_u8_avx512_vnni(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                        std::size_t count) {
  const avx512::AddLanes l = avx512::make_add_lanes(p);
  if (l.in_left_shift)
    add_lanes<true>(l, a, b, out, count);
  else
    add_lanes<false>(l, a, b, out, count);
}

}  // namespace sparseface
