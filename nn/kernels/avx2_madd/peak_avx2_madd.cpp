// Twelve independent multiply-accumulate chains on ymm with AVX2 alone:
// vpmaddwd (16 s16 products summed in pairs into 8 int32 lanes) and the
// vpaddd that accumulates it, the pair the avx2_madd convolution issues per
// 16 MACs. The vpaddd is part of the limit: a vpmaddwd that nothing adds up
// is no multiply-accumulate. In asm so that the accumulators certainly stay
// in registers; two scratch registers take the products in turn (renaming
// makes the twelve chains independent).
#include <immintrin.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_avx2_madd(std::int64_t iterations) {
  const __m256i a = _mm256_set1_epi32(0x00040003), b = _mm256_set1_epi32(0x007f0081);
  std::int64_t n = iterations;
  const double t0 = thread_seconds();
  if (n > 0) {
    __asm__ volatile(
        "1:\n\t"
        "vpmaddwd %[b], %[a], %%ymm12\n\tvpaddd %%ymm12, %%ymm0, %%ymm0\n\t"
        "vpmaddwd %[b], %[a], %%ymm13\n\tvpaddd %%ymm13, %%ymm1, %%ymm1\n\t"
        "vpmaddwd %[b], %[a], %%ymm12\n\tvpaddd %%ymm12, %%ymm2, %%ymm2\n\t"
        "vpmaddwd %[b], %[a], %%ymm13\n\tvpaddd %%ymm13, %%ymm3, %%ymm3\n\t"
        "vpmaddwd %[b], %[a], %%ymm12\n\tvpaddd %%ymm12, %%ymm4, %%ymm4\n\t"
        "vpmaddwd %[b], %[a], %%ymm13\n\tvpaddd %%ymm13, %%ymm5, %%ymm5\n\t"
        "vpmaddwd %[b], %[a], %%ymm12\n\tvpaddd %%ymm12, %%ymm6, %%ymm6\n\t"
        "vpmaddwd %[b], %[a], %%ymm13\n\tvpaddd %%ymm13, %%ymm7, %%ymm7\n\t"
        "vpmaddwd %[b], %[a], %%ymm12\n\tvpaddd %%ymm12, %%ymm8, %%ymm8\n\t"
        "vpmaddwd %[b], %[a], %%ymm13\n\tvpaddd %%ymm13, %%ymm9, %%ymm9\n\t"
        "vpmaddwd %[b], %[a], %%ymm12\n\tvpaddd %%ymm12, %%ymm10, %%ymm10\n\t"
        "vpmaddwd %[b], %[a], %%ymm13\n\tvpaddd %%ymm13, %%ymm11, %%ymm11\n\t"
        "dec %[n]\n\tjnz 1b"
        : [n] "+r"(n)
        : [a] "x"(a), [b] "x"(b)
        : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11", "xmm12",
          "xmm13", "cc");
  }
  return thread_seconds() - t0;
}

}  // namespace sparseface
