// Internal: the timed dot-product loops behind peak.h, one per path; each
// returns this thread's CPU seconds for `iterations` x 12 instructions (CPU
// time, like Google Benchmark's default, so that a shared core's time
// slicing inflates neither the peak nor the kernels).
#pragma once

#include <cstdint>

namespace sparseface {

double thread_seconds();  // CLOCK_THREAD_CPUTIME_ID

double peak_loop_avx512_zmm(std::int64_t iterations);
double peak_loop_avx512_ymm(std::int64_t iterations);
double peak_loop_avx2_madd(std::int64_t iterations);
double peak_loop_avx2_ubsw(std::int64_t iterations);
double peak_loop_avx2_ubsw_s16(std::int64_t iterations);
double peak_loop_avx2_vnni(std::int64_t iterations);
double peak_loop_neon_dot(std::int64_t iterations);

}  // namespace sparseface
