// Residual add (TFLite quantized add) sixteen bytes at a time, equal to
// add_u8_scalar; the tail uses masked loads and stores.
#include <immintrin.h>

#include "nn/kernels/avx512_vnni/requant_avx512.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

struct AddLanes {
  __m512i a_zp, b_zp;
  avx512::RequantLanes a, b, out;
  avx512::RequantOutput o;
};

inline __m128i add16(__m128i qa, __m128i qb, const AddLanes& l) {
  const __m512i a = _mm512_slli_epi32(_mm512_sub_epi32(_mm512_cvtepu8_epi32(qa), l.a_zp), AddParams::kLeftShift);
  const __m512i b = _mm512_slli_epi32(_mm512_sub_epi32(_mm512_cvtepu8_epi32(qb), l.b_zp), AddParams::kLeftShift);
  const __m512i sum = _mm512_add_epi32(avx512::multiply_by_quantized_multiplier(a, l.a),
                                       avx512::multiply_by_quantized_multiplier(b, l.b));
  return _mm512_cvtepi32_epi8(avx512::requantize<true>(sum, l.out, l.o));
}

}  // namespace

void add_u8_avx512_vnni(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b,
                        std::uint8_t* out, std::size_t count) {
  const AddLanes l{_mm512_set1_epi32(p.a_zero_point),
                   _mm512_set1_epi32(p.b_zero_point),
                   avx512::broadcast_lanes(p.a_multiplier.multiplier, p.a_multiplier.shift),
                   avx512::broadcast_lanes(p.b_multiplier.multiplier, p.b_multiplier.shift),
                   avx512::broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
                   {_mm512_set1_epi32(p.output_zero_point), _mm512_set1_epi32(p.output_min),
                    _mm512_set1_epi32(p.output_max)}};
  std::size_t i = 0;
  for (; i + 16 <= count; i += 16) {
    const __m128i qa = _mm_loadu_si128(reinterpret_cast<const __m128i*>(a + i));
    const __m128i qb = _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), add16(qa, qb, l));
  }
  if (i < count) {
    const __mmask16 mask = __mmask16((1u << (count - i)) - 1u);
    const __m128i qa = _mm_maskz_loadu_epi8(mask, a + i);
    const __m128i qb = _mm_maskz_loadu_epi8(mask, b + i);
    _mm_mask_storeu_epi8(out + i, mask, add16(qa, qb, l));
  }
}

}  // namespace sparseface
