// Twelve independent VEX vpdpbusd chains on ymm (AVX-VNNI), in asm so that
// the accumulators certainly stay in registers.
#include <immintrin.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_avx2_vnni(std::int64_t iterations) {
  const __m256i a = _mm256_set1_epi32(0x01020304), b = _mm256_set1_epi32(0x01fe01fe);
  std::int64_t n = iterations;
  const double t0 = thread_seconds();
  if (n > 0) {
    __asm__ volatile(
        "1:\n\t"
        "%{vex%} vpdpbusd %[b], %[a], %%ymm0\n\t%{vex%} vpdpbusd %[b], %[a], %%ymm1\n\t"
        "%{vex%} vpdpbusd %[b], %[a], %%ymm2\n\t%{vex%} vpdpbusd %[b], %[a], %%ymm3\n\t"
        "%{vex%} vpdpbusd %[b], %[a], %%ymm4\n\t%{vex%} vpdpbusd %[b], %[a], %%ymm5\n\t"
        "%{vex%} vpdpbusd %[b], %[a], %%ymm6\n\t%{vex%} vpdpbusd %[b], %[a], %%ymm7\n\t"
        "%{vex%} vpdpbusd %[b], %[a], %%ymm8\n\t%{vex%} vpdpbusd %[b], %[a], %%ymm9\n\t"
        "%{vex%} vpdpbusd %[b], %[a], %%ymm10\n\t%{vex%} vpdpbusd %[b], %[a], %%ymm11\n\t"
        "dec %[n]\n\tjnz 1b"
        : [n] "+r"(n)
        : [a] "x"(a), [b] "x"(b)
        : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11", "cc");
  }
  return thread_seconds() - t0;
}

}  // namespace sparseface
