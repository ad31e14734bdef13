// The machine's peak int8 multiply-accumulate rate on one core for one path:
// a loop of independent dot-product instructions (12 accumulators, so the
// loop is bound by throughput, not latency), timed in thread CPU time. The
// kernel benchmarks report their rate as a share of this.
#pragma once

#include <cstdint>

#include "common/result.h"
#include "nn/kernels/isa.h"

namespace sparseface {

struct PeakRate {
  Isa isa = Isa::scalar;
  int vector_bits = 0;  // 512 (zmm), 256 (ymm), 128 (NEON)
  std::int64_t macs_per_instruction = 0;
  double gmacs = 0.0;  // best of the repeats, 1e9 MAC/s
};

// `instructions` dot products per repeat (rounded to a multiple of 12), best
// of `repeats`. avx512_vnni measures zmm vpdpbusd, avx2_vnni ymm (VEX) vpdpbusd,
// avx2_madd ymm vpmaddwd + vpaddd (16 MACs), neon_dot sdot; scalar and
// unavailable paths are errors.
Result<PeakRate> measure_peak(Isa isa, std::int64_t instructions = 240'000'000, int repeats = 5);

// avx2_madd's second microkernel (layers with weights in [-64, 64]):
// vpmaddubsw + vpmaddwd(ones) + vpaddd, 32 MACs per triple. Requires
// avx2_madd.
Result<PeakRate> measure_peak_avx2_ubsw(std::int64_t instructions = 240'000'000, int repeats = 5);

// avx2_madd's third (7-bit activations and weights): two vpmaddubsw,
// vpaddw, vpmaddwd(ones), vpaddd, 64 MACs per five; `instructions` counts
// the five-instruction groups. Requires avx2_madd.
Result<PeakRate> measure_peak_avx2_ubsw_s16(std::int64_t instructions = 120'000'000, int repeats = 5);

// The same loop on ymm with the EVEX (AVX-512 VL) encoding: the 256-bit rate
// of an AVX-512 VNNI machine without AVX-VNNI. Requires avx512_vnni.
Result<PeakRate> measure_peak_avx512_ymm(std::int64_t instructions = 240'000'000, int repeats = 5);

}  // namespace sparseface
