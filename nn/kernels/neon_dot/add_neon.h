// The residual add's arithmetic (TFLite quantized add, elementwise.h) on 4
// int32 lanes: the one NEON definition, shared by the standalone add
// (add_neon_dot.cpp) and the convolution epilogue that fuses it
// (conv_neon_dot.cpp). Internal linkage: built only with the NEON flags.
#pragma once

#include <arm_neon.h>

#include "nn/kernels/elementwise.h"
#include "nn/kernels/neon_dot/requant_neon.h"

namespace sparseface::neon {
namespace {

struct AddLanes {
  int32x4_t a_zp, b_zp;
  RequantLanes a, b, out;
  RequantOutput o;
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {vdupq_n_s32(p.a_zero_point),
          vdupq_n_s32(p.b_zero_point),
          broadcast_lanes(p.a_multiplier.multiplier, p.a_multiplier.shift),
          broadcast_lanes(p.b_multiplier.multiplier, p.b_multiplier.shift),
          broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
          {vdupq_n_s32(p.output_zero_point), vdupq_n_s32(p.output_min), vdupq_n_s32(p.output_max)}};
}

// qa, qb: 4 codes as int32 lanes in [0, 255]; the sum's codes as int32
// lanes in [output_min, output_max].
inline int32x4_t add_codes(int32x4_t qa, int32x4_t qb, const AddLanes& l) {
  const int32x4_t a = vshlq_n_s32(vsubq_s32(qa, l.a_zp), AddParams::kLeftShift);
  const int32x4_t b = vshlq_n_s32(vsubq_s32(qb, l.b_zp), AddParams::kLeftShift);
  const int32x4_t sum = vaddq_s32(multiply_by_quantized_multiplier(a, l.a), multiply_by_quantized_multiplier(b, l.b));
  return requantize<true>(sum, l.out, l.o);
}

}  // namespace
}  // namespace sparseface::neon
