// Residual add (TFLite quantized add) 32 bytes at a time, equal to
// add_u8_scalar (the arithmetic: add_avx2.h); the tail goes through a small
// stack buffer. Plain AVX2 (no dot products), so one copy built with -mavx2
// -mfma serves both ymm paths, avx2_madd and avx2_vnni.
#include <immintrin.h>

#include <cstring>

#include "nn/kernels/avx2/add_avx2.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

constexpr std::size_t kStep = 32;

using avx2::AddLanes;
using avx2::input_side;
using avx2::InputLanes;
using avx2::make_input_lanes;

// make_add_params keeps the input multipliers at or below 1/2, so their left
// shifts are 0 (kInLeftShift false) unless the parameters came from
// elsewhere; the output's may be positive.
template <bool kInLeftShift, bool kOutLeftShift>
inline __m256i add32(const std::uint8_t* pa, const std::uint8_t* pb, const AddLanes& l) {
  __m256i sum[4];
  for (int j = 0; j < 4; ++j) {
    const __m256i qa = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pa + 8 * j)));
    const __m256i qb = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pb + 8 * j)));
    sum[j] = avx2::add_scaled<kInLeftShift, kOutLeftShift>(qa, qb, l);
  }
  return avx2::pack_bytes(sum[0], sum[1], sum[2], sum[3], l.o);
}

template <bool kInLeftShift, bool kOutLeftShift>
void add_lanes(const AddLanes& l, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, std::size_t count) {
  std::size_t i = 0;
  for (; i + kStep <= count; i += kStep) {
    const __m256i bytes = add32<kInLeftShift, kOutLeftShift>(a + i, b + i, l);
    std::memcpy(out + i, &bytes, kStep);
  }
  if (i < count) {
    std::uint8_t ta[kStep] = {}, tb[kStep] = {};
    std::memcpy(ta, a + i, count - i);
    std::memcpy(tb, b + i, count - i);
    const __m256i bytes = add32<kInLeftShift, kOutLeftShift>(ta, tb, l);
    std::memcpy(out + i, &bytes, count - i);
  }
}

}  // namespace

void add_input_side_avx2(const AddParams& p, const std::uint8_t* q, std::int32_t* out, std::size_t count) {
  const InputLanes a = make_input_lanes(p.a_zero_point, p.a_multiplier);
  for (std::size_t i = 0; i + 8 <= count; i += 8) {
    const __m256i v = input_side(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(q + i))), a);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), v);
  }
}

void add_u8_avx2(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                 std::size_t count) {
  const AddLanes l = avx2::make_add_lanes(p);
  const bool in_left = l.in_left_shift, out_left = l.out_left_shift;
  if (in_left) {
    if (out_left)
      add_lanes<true, true>(l, a, b, out, count);
    else
      add_lanes<true, false>(l, a, b, out, count);
  } else if (out_left) {
    add_lanes<false, true>(l, a, b, out, count);
  } else {
    add_lanes<false, false>(l, a, b, out, count);
  }
}

}  // namespace sparseface
