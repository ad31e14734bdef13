// Residual add 32 bytes at a time, equal to add_u8_scalar (the arithmetic:
// add_avx2.h); the tail goes through a small stack buffer. Plain AVX2 (no
// dot products), so one copy built with -mavx2 -mfma serves both ymm paths,
// avx2_madd and avx2_vnni.
#include <immintrin.h>

#include <cstring>

#include "nn/kernels/avx2/add_avx2.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {

void add_u8_avx2(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                 std::size_t count) {
  constexpr std::size_t kStep = 32;
  const avx2::AddLanes l = avx2::make_add_lanes(p);
  std::size_t i = 0;
  for (; i + kStep <= count; i += kStep) {
    const __m256i qa = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + i));
    const __m256i qb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + i));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), avx2::add_bytes(qa, qb, l));
  }
  if (i < count) {
    std::uint8_t ta[kStep] = {}, tb[kStep] = {};
    std::memcpy(ta, a + i, count - i);
    std::memcpy(tb, b + i, count - i);
    const __m256i qa = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ta));
    const __m256i qb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tb));
    const __m256i bytes = avx2::add_bytes(qa, qb, l);
    std::memcpy(out + i, &bytes, count - i);
  }
}

}  // namespace sparseface
