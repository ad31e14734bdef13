// Twelve independent multiply-accumulate chains of the avx2_madd path's
// ubsw_s16 microkernel: two vpmaddubsw (64 u8 x s8 products summed in pairs
// into s16), the vpaddw that adds the two, vpmaddwd against ones (into 8
// int32 lanes) and the vpaddd that accumulates them, 64 MACs per five. In
// asm so that the accumulators certainly stay in registers; two scratch
// registers take the products (renaming makes the chains independent),
// which leaves two for the input bytes and the ones (16 ymm); the weights
// are a memory operand, as in the kernel.
#include <immintrin.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_avx2_ubsw_s16(std::int64_t iterations) {
  // Bytes 3 and 4, weights 64 and -63: pair sums 3 * 64 + 4 * -63 = -60, two of them -120.
  const __m256i a = _mm256_set1_epi16(0x0403), b = _mm256_set1_epi16(std::int16_t(0xc140)), ones = _mm256_set1_epi16(1);
  std::int64_t n = iterations;
  const double t0 = thread_seconds();
  if (n > 0) {
#define SPARSEFACE_UBSW_S16_CHAIN(acc)                                         \
  "vpmaddubsw %[b], %[a], %%ymm12\n\tvpmaddubsw %[b], %[a], %%ymm13\n\t"       \
  "vpaddw %%ymm13, %%ymm12, %%ymm12\n\tvpmaddwd %[ones], %%ymm12, %%ymm12\n\t" \
  "vpaddd %%ymm12, %%" acc ", %%" acc "\n\t"
    __asm__ volatile(
        "1:\n\t" SPARSEFACE_UBSW_S16_CHAIN("ymm0") SPARSEFACE_UBSW_S16_CHAIN("ymm1") SPARSEFACE_UBSW_S16_CHAIN("ymm2")
            SPARSEFACE_UBSW_S16_CHAIN("ymm3") SPARSEFACE_UBSW_S16_CHAIN("ymm4") SPARSEFACE_UBSW_S16_CHAIN("ymm5")
                SPARSEFACE_UBSW_S16_CHAIN("ymm6") SPARSEFACE_UBSW_S16_CHAIN("ymm7") SPARSEFACE_UBSW_S16_CHAIN("ymm8")
                    SPARSEFACE_UBSW_S16_CHAIN("ymm9") SPARSEFACE_UBSW_S16_CHAIN("ymm10")
                        SPARSEFACE_UBSW_S16_CHAIN("ymm11") "dec %[n]\n\tjnz 1b"
        : [n] "+r"(n)
        : [a] "x"(a), [b] "m"(b), [ones] "x"(ones)
        : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11", "xmm12",
          "xmm13", "cc");
#undef SPARSEFACE_UBSW_S16_CHAIN
  }
  return thread_seconds() - t0;
}

}  // namespace sparseface
