// Twelve independent sdot chains on 128-bit vectors, in asm so that the
// accumulators certainly stay in registers.
#include <arm_neon.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_neon_dot(std::int64_t iterations) {
  const int8x16_t a = vdupq_n_s8(3), b = vdupq_n_s8(-5);
  std::int64_t n = iterations;
  const double t0 = thread_seconds();
  if (n > 0) {
    __asm__ volatile(
        "1:\n\t"
        "sdot v0.4s, %[a].16b, %[b].16b\n\tsdot v1.4s, %[a].16b, %[b].16b\n\t"
        "sdot v2.4s, %[a].16b, %[b].16b\n\tsdot v3.4s, %[a].16b, %[b].16b\n\t"
        "sdot v4.4s, %[a].16b, %[b].16b\n\tsdot v5.4s, %[a].16b, %[b].16b\n\t"
        "sdot v6.4s, %[a].16b, %[b].16b\n\tsdot v7.4s, %[a].16b, %[b].16b\n\t"
        "sdot v16.4s, %[a].16b, %[b].16b\n\tsdot v17.4s, %[a].16b, %[b].16b\n\t"
        "sdot v18.4s, %[a].16b, %[b].16b\n\tsdot v19.4s, %[a].16b, %[b].16b\n\t"
        "subs %[n], %[n], #1\n\tb.ne 1b"
        : [n] "+r"(n)
        : [a] "w"(a), [b] "w"(b)
        : "v0", "v1", "v2", "v3", "v4", "v5", "v6", "v7", "v16", "v17", "v18", "v19", "cc");
  }
  return thread_seconds() - t0;
}

}  // namespace sparseface
