// Float to uint8 (quantize_u8_value, elementwise.h) 32 values a step, equal
// to quantize_u8_scalar; the tail goes through the scalar definition.
#include <immintrin.h>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

inline __m256i quantize8(const float* in, __m256 inverse_scale, __m256 zero_point, __m256 top) {
  // Built with -ffp-contract=off (nn/kernels/CMakeLists.txt): a multiply,
  // then an add, as the scalar definition rounds.
  __m256 v = _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(in), inverse_scale), zero_point);
  // max_ps returns its second operand when the first is NaN: 0, as defined.
  v = _mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), top);
  return _mm256_cvttps_epi32(_mm256_add_ps(v, _mm256_set1_ps(0.5f)));
}

}  // namespace

void quantize_u8_avx2(float inverse_scale, float zero_point, const float* in, std::uint8_t* out, std::size_t count,
                      std::uint8_t max_code) {
  const __m256 scale = _mm256_set1_ps(inverse_scale), zp = _mm256_set1_ps(zero_point);
  const __m256 top = _mm256_set1_ps(static_cast<float>(max_code));
  std::size_t i = 0;
  for (; i + 32 <= count; i += 32) {
    const __m256i a = quantize8(in + i, scale, zp, top), b = quantize8(in + i + 8, scale, zp, top);
    const __m256i c = quantize8(in + i + 16, scale, zp, top), d = quantize8(in + i + 24, scale, zp, top);
    // Lanes in [0, max_code]: the packs change nothing; the permute undoes their
    // per-half order.
    const __m256i bytes =
        _mm256_permutevar8x32_epi32(_mm256_packus_epi16(_mm256_packs_epi32(a, b), _mm256_packs_epi32(c, d)),
                                    _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), bytes);
  }
  for (; i < count; ++i) out[i] = quantize_u8_value(in[i], inverse_scale, zero_point, max_code);
}

}  // namespace sparseface
