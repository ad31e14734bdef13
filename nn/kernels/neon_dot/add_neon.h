// The residual add's arithmetic (elementwise.h) on 4 int32 lanes: the one
// NEON definition, shared by the standalone add (add_neon_dot.cpp) and the
// convolution epilogue that fuses it (conv_neon_dot.cpp). Internal linkage:
// built only with the NEON flags.
#pragma once

#include <arm_neon.h>

#include "nn/kernels/elementwise.h"

namespace sparseface::neon {
namespace {

struct AddLanes {
  int32x4_t a_multiplier, b_multiplier, offset;
  int32x4_t right_shift;  // -shift: vshlq_s32 shifts right, arithmetically
  int32x4_t out_min, out_max;
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {vdupq_n_s32(p.a_multiplier), vdupq_n_s32(p.b_multiplier), vdupq_n_s32(p.offset),
          vdupq_n_s32(-p.shift),       vdupq_n_s32(p.output_min),   vdupq_n_s32(p.output_max)};
}

// qa, qb: 4 codes as int32 lanes in [0, 255]; the sum's codes as int32
// lanes in [output_min, output_max].
inline int32x4_t add_codes(int32x4_t qa, int32x4_t qb, const AddLanes& l) {
  const int32x4_t sum = vmlaq_s32(vmlaq_s32(l.offset, qa, l.a_multiplier), qb, l.b_multiplier);
  return vminq_s32(vmaxq_s32(vshlq_s32(sum, l.right_shift), l.out_min), l.out_max);
}

}  // namespace
}  // namespace sparseface::neon
