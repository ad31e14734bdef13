// Twelve independent vpdpbusd chains (zmm, and ymm with the EVEX encoding):
// more than latency x throughput, so the loop runs at the instruction's
// throughput. Written in asm so that the twelve accumulators certainly stay
// in registers (with intrinsics GCC kept them in memory).
#include <immintrin.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

#define SPARSEFACE_DP12(op, reg)                                                                        \
  op " %[b], %[a], %%" reg "0\n\t" op " %[b], %[a], %%" reg "1\n\t" op " %[b], %[a], %%" reg "2\n\t" op \
     " %[b], %[a], %%" reg "3\n\t" op " %[b], %[a], %%" reg "4\n\t" op " %[b], %[a], %%" reg "5\n\t" op \
     " %[b], %[a], %%" reg "6\n\t" op " %[b], %[a], %%" reg "7\n\t" op " %[b], %[a], %%" reg "8\n\t" op \
     " %[b], %[a], %%" reg "9\n\t" op " %[b], %[a], %%" reg "10\n\t" op " %[b], %[a], %%" reg "11\n\t"

double peak_loop_avx512_zmm(std::int64_t iterations) {
  const __m512i a = _mm512_set1_epi32(0x01020304), b = _mm512_set1_epi32(0x01fe01fe);
  std::int64_t n = iterations;
  const double t0 = thread_seconds();
  if (n > 0) {
    __asm__ volatile("1:\n\t" SPARSEFACE_DP12("vpdpbusd", "zmm") "dec %[n]\n\tjnz 1b"
                     : [n] "+r"(n)
                     : [a] "v"(a), [b] "v"(b)
                     : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11",
                       "cc");
  }
  return thread_seconds() - t0;
}

double peak_loop_avx512_ymm(std::int64_t iterations) {
  const __m256i a = _mm256_set1_epi32(0x01020304), b = _mm256_set1_epi32(0x01fe01fe);
  std::int64_t n = iterations;
  const double t0 = thread_seconds();
  if (n > 0) {
    __asm__ volatile("1:\n\t" SPARSEFACE_DP12("%{evex%} vpdpbusd", "ymm") "dec %[n]\n\tjnz 1b"
                     : [n] "+r"(n)
                     : [a] "v"(a), [b] "v"(b)
                     : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11",
                       "cc");
  }
  return thread_seconds() - t0;
}

#undef SPARSEFACE_DP12

}  // namespace sparseface
