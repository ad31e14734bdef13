#include "nn/kernels/peak.h"

#include <algorithm>
#include <ctime>
#include <string>

#include "nn/kernels/peak_loops.h"

namespace sparseface {

double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

namespace {

Result<PeakRate> measure(Isa isa, int bits, std::int64_t macs, double (*loop)(std::int64_t), std::int64_t instructions,
                         int repeats) {
  if (instructions < 12 || repeats < 1) {
    return Error{ErrorCode::kInvalidArgument, "peak: need at least 12 instructions and one repeat"};
  }
  const std::int64_t iterations = instructions / 12;
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) best = std::min(best, loop(iterations));
  PeakRate p;
  p.isa = isa;
  p.vector_bits = bits;
  p.macs_per_instruction = macs;
  p.gmacs = double(iterations) * 12.0 * double(macs) / best * 1e-9;
  return p;
}

Error unavailable(Isa isa) {
  return Error{ErrorCode::kInvalidArgument,
               std::string("peak: path ") + to_string(isa) + " has no dot-product loop here"};
}

}  // namespace

Result<PeakRate> measure_peak(Isa isa, std::int64_t instructions, int repeats) {
  if (!isa_available(isa)) return unavailable(isa);
  switch (isa) {
#if defined(SPARSEFACE_NN_HAVE_AVX512_VNNI)
    case Isa::avx512_vnni: return measure(isa, 512, 64, &peak_loop_avx512_zmm, instructions, repeats);
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX2_MADD)
    // 16 MACs per vpmaddwd (+ vpaddd) on ymm.
    case Isa::avx2_madd: return measure(isa, 256, 16, &peak_loop_avx2_madd, instructions, repeats);
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX2_VNNI)
    case Isa::avx2_vnni: return measure(isa, 256, 32, &peak_loop_avx2_vnni, instructions, repeats);
#endif
#if defined(SPARSEFACE_NN_HAVE_NEON_DOT)
    case Isa::neon_dot: return measure(isa, 128, 16, &peak_loop_neon_dot, instructions, repeats);
#endif
    default: return unavailable(isa);
  }
}

Result<PeakRate> measure_peak_avx2_ubsw(std::int64_t instructions, int repeats) {
#if defined(SPARSEFACE_NN_HAVE_AVX2_MADD)
  if (isa_available(Isa::avx2_madd)) {
    return measure(Isa::avx2_madd, 256, 32, &peak_loop_avx2_ubsw, instructions, repeats);
  }
#endif
  (void)instructions;
  (void)repeats;
  return unavailable(Isa::avx2_madd);
}

Result<PeakRate> measure_peak_avx2_ubsw_s16(std::int64_t instructions, int repeats) {
#if defined(SPARSEFACE_NN_HAVE_AVX2_MADD)
  if (isa_available(Isa::avx2_madd)) {
    return measure(Isa::avx2_madd, 256, 64, &peak_loop_avx2_ubsw_s16, instructions, repeats);
  }
#endif
  (void)instructions;
  (void)repeats;
  return unavailable(Isa::avx2_madd);
}

Result<PeakRate> measure_peak_avx512_ymm(std::int64_t instructions, int repeats) {
#if defined(SPARSEFACE_NN_HAVE_AVX512_VNNI)
  if (isa_available(Isa::avx512_vnni)) {
    return measure(Isa::avx512_vnni, 256, 32, &peak_loop_avx512_ymm, instructions, repeats);
  }
#endif
  (void)instructions;
  (void)repeats;
  return unavailable(Isa::avx512_vnni);
}

}  // namespace sparseface
