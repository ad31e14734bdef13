// Residual add (TFLite quantized add) eight bytes at a time, equal to
// add_u8_scalar; the tail goes through a small stack buffer. Plain AVX2 (no
// dot products), so one copy built with -mavx2 -mfma serves both ymm paths,
// avx2_madd and avx2_vnni.
#include <immintrin.h>

#include <cstring>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

struct AddLanes {
  __m256i a_zp, b_zp;
  avx2::RequantLanes a, b, out;
  avx2::RequantOutput o;
};

inline std::uint64_t add8(const std::uint8_t* pa, const std::uint8_t* pb, const AddLanes& l) {
  const __m256i qa = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pa)));
  const __m256i qb = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pb)));
  const __m256i a = _mm256_slli_epi32(_mm256_sub_epi32(qa, l.a_zp), AddParams::kLeftShift);
  const __m256i b = _mm256_slli_epi32(_mm256_sub_epi32(qb, l.b_zp), AddParams::kLeftShift);
  const __m256i sum = _mm256_add_epi32(avx2::multiply_by_quantized_multiplier(a, l.a),
                                       avx2::multiply_by_quantized_multiplier(b, l.b));
  return avx2::to_bytes(avx2::requantize<true>(sum, l.out, l.o));
}

}  // namespace

void add_u8_avx2(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                 std::size_t count) {
  const AddLanes l{_mm256_set1_epi32(p.a_zero_point),
                   _mm256_set1_epi32(p.b_zero_point),
                   avx2::broadcast_lanes(p.a_multiplier.multiplier, p.a_multiplier.shift),
                   avx2::broadcast_lanes(p.b_multiplier.multiplier, p.b_multiplier.shift),
                   avx2::broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
                   {_mm256_set1_epi32(p.output_zero_point), _mm256_set1_epi32(p.output_min),
                    _mm256_set1_epi32(p.output_max)}};
  std::size_t i = 0;
  for (; i + 8 <= count; i += 8) {
    const std::uint64_t bytes = add8(a + i, b + i, l);
    std::memcpy(out + i, &bytes, 8);
  }
  if (i < count) {
    std::uint8_t ta[8] = {}, tb[8] = {};
    std::memcpy(ta, a + i, count - i);
    std::memcpy(tb, b + i, count - i);
    const std::uint64_t bytes = add8(ta, tb, l);
    std::memcpy(out + i, &bytes, count - i);
  }
}

}  // namespace sparseface
