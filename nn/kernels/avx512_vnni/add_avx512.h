// The residual add's arithmetic (TFLite quantized add, elementwise.h) on 16
// int32 lanes: the one AVX-512 definition, shared by the standalone add
// (add_avx512_vnni.cpp) and the convolution epilogue that fuses it
// (conv_avx512_vnni.cpp). Internal linkage, as requant_avx512.h.
#pragma once

#include <immintrin.h>

#include "nn/kernels/avx512_vnni/requant_avx512.h"
#include "nn/kernels/elementwise.h"

namespace sparseface::avx512 {
namespace {

struct AddLanes {
  __m512i a_zp, b_zp;
  RequantLanes a, b, out;
  RequantOutput o;
};

inline AddLanes make_add_lanes(const AddParams& p) {
  return {_mm512_set1_epi32(p.a_zero_point),
          _mm512_set1_epi32(p.b_zero_point),
          broadcast_lanes(p.a_multiplier.multiplier, p.a_multiplier.shift),
          broadcast_lanes(p.b_multiplier.multiplier, p.b_multiplier.shift),
          broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
          {_mm512_set1_epi32(p.output_zero_point), _mm512_set1_epi32(p.output_min),
           _mm512_set1_epi32(p.output_max)}};
}

// qa, qb: 16 codes as int32 lanes in [0, 255]; the sum's codes as int32
// lanes in [output_min, output_max].
inline __m512i add_codes(__m512i qa, __m512i qb, const AddLanes& l) {
  const __m512i a = _mm512_slli_epi32(_mm512_sub_epi32(qa, l.a_zp), AddParams::kLeftShift);
  const __m512i b = _mm512_slli_epi32(_mm512_sub_epi32(qb, l.b_zp), AddParams::kLeftShift);
  const __m512i sum = _mm512_add_epi32(multiply_by_quantized_multiplier(a, l.a), multiply_by_quantized_multiplier(b, l.b));
  return requantize<true>(sum, l.out, l.o);
}

}  // namespace
}  // namespace sparseface::avx512
