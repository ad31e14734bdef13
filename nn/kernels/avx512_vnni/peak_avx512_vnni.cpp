// Twelve independent vpdpbusd chains (zmm, and ymm with the EVEX encoding):
// more than latency x throughput (about 4 x 2 per cycle), so the loop runs at
// the instruction's throughput.
#include <immintrin.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_avx512_zmm(std::int64_t iterations) {
  __m512i acc[12];
  for (int j = 0; j < 12; ++j) acc[j] = _mm512_set1_epi32(j);
  const __m512i a = _mm512_set1_epi32(0x01020304), b = _mm512_set1_epi32(0x01fe01fe);
  const double t0 = thread_seconds();
  for (std::int64_t i = 0; i < iterations; ++i) {
#pragma GCC unroll 12
    for (int j = 0; j < 12; ++j) {
      acc[j] = _mm512_dpbusd_epi32(acc[j], a, b);
      __asm__ volatile("" : "+v"(acc[j]));  // keeps every chain alive and in a register
    }
  }
  const double t1 = thread_seconds();
  __m512i sum = acc[0];
  for (int j = 1; j < 12; ++j) sum = _mm512_add_epi32(sum, acc[j]);
  alignas(64) int lanes[16];
  _mm512_store_si512(lanes, sum);
  volatile int sink = lanes[0];
  (void)sink;
  return t1 - t0;
}

double peak_loop_avx512_ymm(std::int64_t iterations) {
  __m256i acc[12];
  for (int j = 0; j < 12; ++j) acc[j] = _mm256_set1_epi32(j);
  const __m256i a = _mm256_set1_epi32(0x01020304), b = _mm256_set1_epi32(0x01fe01fe);
  const double t0 = thread_seconds();
  for (std::int64_t i = 0; i < iterations; ++i) {
#pragma GCC unroll 12
    for (int j = 0; j < 12; ++j) {
      acc[j] = _mm256_dpbusd_epi32(acc[j], a, b);
      __asm__ volatile("" : "+v"(acc[j]));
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
