// Twelve independent sdot chains on 128-bit vectors.
#include <arm_neon.h>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double peak_loop_neon_dot(std::int64_t iterations) {
  int32x4_t acc[12];
  for (int j = 0; j < 12; ++j) acc[j] = vdupq_n_s32(j);
  const int8x16_t a = vdupq_n_s8(3), b = vdupq_n_s8(-5);
  const double t0 = thread_seconds();
  for (std::int64_t i = 0; i < iterations; ++i) {
#pragma GCC unroll 12
    for (int j = 0; j < 12; ++j) {
      acc[j] = vdotq_s32(acc[j], a, b);
      __asm__ volatile("" : "+w"(acc[j]));  // keeps every chain alive and in a register
    }
  }
  const double t1 = thread_seconds();
  int32x4_t sum = acc[0];
  for (int j = 1; j < 12; ++j) sum = vaddq_s32(sum, acc[j]);
  volatile int sink = vgetq_lane_s32(sum, 0);
  (void)sink;
  return t1 - t0;
}

}  // namespace sparseface
