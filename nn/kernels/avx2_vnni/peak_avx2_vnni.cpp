// Twelve independent VEX vpdpbusd chains on ymm (AVX-VNNI).
#include <immintrin.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_avx2_vnni(std::int64_t iterations) {
  __m256i acc[12];
  for (int j = 0; j < 12; ++j) acc[j] = _mm256_set1_epi32(j);
  const __m256i a = _mm256_set1_epi32(0x01020304), b = _mm256_set1_epi32(0x01fe01fe);
  const double t0 = thread_seconds();
  for (std::int64_t i = 0; i < iterations; ++i) {
#pragma GCC unroll 12
    for (int j = 0; j < 12; ++j) {
      acc[j] = _mm256_dpbusd_avx_epi32(acc[j], a, b);
      __asm__ volatile("" : "+x"(acc[j]));  // keeps every chain alive and in a register
    }
  }
  const double t1 = thread_seconds();
  __m256i sum = acc[0];
  for (int j = 1; j < 12; ++j) sum = _mm256_add_epi32(sum, acc[j]);
  volatile int sink = _mm256_extract_epi32(sum, 0);
  (void)sink;
  return t1 - t0;
}

}  // namespace sparseface
