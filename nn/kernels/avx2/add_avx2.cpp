// Residual add (TFLite quantized add) 32 bytes at a time, equal to
// add_u8_scalar; the tail goes through a small stack buffer. Plain AVX2 (no
// dot products), so one copy built with -mavx2 -mfma serves both ymm paths,
// avx2_madd and avx2_vnni.
#include <immintrin.h>

#include <cstring>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

constexpr std::size_t kStep = 32;

// One input's constants: its zero point, its multiplier split at bit 11
// (input_side) and its rounding lanes (also the 64-bit path's).
struct InputLanes {
  __m256i zp, m_hi, m_lo;
  avx2::RequantLanes lanes;
};

InputLanes make_input_lanes(std::int32_t zero_point, QuantizedMultiplier m) {
  return {_mm256_set1_epi32(zero_point), _mm256_set1_epi32(m.multiplier >> 11),
          _mm256_set1_epi32(m.multiplier & 0x7ff), avx2::broadcast_lanes(m.multiplier, m.shift)};
}

struct AddLanes {
  InputLanes a, b;
  avx2::RequantLanes out;
  avx2::RequantOutput o;
};

// One input's MultiplyByQuantizedMultiplier((q - zp) << 20, m) for a
// multiplier without left shift, in 32-bit lanes. SRDHM of d * 2^20 by m is
// floor((d * 2^20 * m + 2^30) / 2^31) (the AVX2 srdhm, equal to gemmlowp's)
// = floor((d * m + 2^10) / 2^11); with m = m_hi * 2^11 + m_lo, m_lo < 2^11,
// that is d * m_hi + ((d * m_lo + 2^10) >> 11), exactly: |d| <= 255, so
// d * m_hi < 2^28 and d * m_lo < 2^19 fit int32, and d * m_hi * 2^11 is a
// whole multiple of 2^11. Five ops where the 64-bit products took ten.
static_assert(AddParams::kLeftShift == 20, "input_side splits the multiplier at 31 - 20 bits");
inline __m256i input_side(__m256i q, const InputLanes& in) {
  const __m256i d = _mm256_sub_epi32(q, in.zp);
  const __m256i hi = _mm256_mullo_epi32(d, in.m_hi);
  // vpmaddwd: low half of d (d itself, |d| <= 255) times m_lo, plus d's
  // sign-extension half times m_lo's high half, which is 0.
  const __m256i lo = _mm256_madd_epi16(d, in.m_lo);
  const __m256i x = _mm256_add_epi32(hi, _mm256_srai_epi32(_mm256_add_epi32(lo, _mm256_set1_epi32(1 << 10)), 11));
  return avx2::rounding_divide_by_pot(x, in.lanes);
}

// make_add_params keeps the input multipliers at or below 1/2, so their left
// shifts are 0 (kInLeftShift false) unless the parameters came from
// elsewhere; the output's may be positive.
template <bool kInLeftShift, bool kOutLeftShift>
inline __m256i add32(const std::uint8_t* pa, const std::uint8_t* pb, const AddLanes& l) {
  __m256i sum[4];
  for (int j = 0; j < 4; ++j) {
    const __m256i qa = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pa + 8 * j)));
    const __m256i qb = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pb + 8 * j)));
    __m256i a, b;
    if constexpr (kInLeftShift) {
      a = avx2::multiply_by_quantized_multiplier<true>(
          _mm256_slli_epi32(_mm256_sub_epi32(qa, l.a.zp), AddParams::kLeftShift), l.a.lanes);
      b = avx2::multiply_by_quantized_multiplier<true>(
          _mm256_slli_epi32(_mm256_sub_epi32(qb, l.b.zp), AddParams::kLeftShift), l.b.lanes);
    } else {
      a = input_side(qa, l.a);
      b = input_side(qb, l.b);
    }
    sum[j] = avx2::multiply_by_quantized_multiplier<kOutLeftShift>(_mm256_add_epi32(a, b), l.out);
  }
  return avx2::pack_bytes(sum[0], sum[1], sum[2], sum[3], l.o);
}

template <bool kInLeftShift, bool kOutLeftShift>
void add_lanes(const AddLanes& l, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
               std::size_t count) {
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
  const AddLanes l{make_input_lanes(p.a_zero_point, p.a_multiplier), make_input_lanes(p.b_zero_point, p.b_multiplier),
                   avx2::broadcast_lanes(p.out_multiplier.multiplier, p.out_multiplier.shift),
                   avx2::make_output(p.output_zero_point, p.output_min, p.output_max)};
  const bool in_left = p.a_multiplier.shift > 0 || p.b_multiplier.shift > 0;
  const bool out_left = p.out_multiplier.shift > 0;
  if (in_left) {
    if (out_left) add_lanes<true, true>(l, a, b, out, count);
    else add_lanes<true, false>(l, a, b, out, count);
  } else if (out_left) {
    add_lanes<false, true>(l, a, b, out, count);
  } else {
    add_lanes<false, false>(l, a, b, out, count);
  }
}

}  // namespace sparseface
