// Elementwise and pooling int8 kernels on uint8 NHWC tensors (batch 1): the
// residual add, max pooling and global average pooling. Parameters are made
// and checked once at load (make_*, check_*); the run functions neither check
// nor allocate. Every Isa gives the same bytes as Isa::scalar.
#pragma once

#include <cstddef>
#include <cstdint>

#include "common/result.h"
#include "nn/kernels/isa.h"
#include "nn/kernels/requant.h"

namespace sparseface {

// Residual add in 16-bit fixed point. Each input's scale relative to the
// output's is a multiplier of at most 15 bits; the zero points and the
// rounding are folded into one offset:
//   out = clamp((qa * a_mult + qb * b_mult + offset) >> shift, out_min, out_max)
//   a_mult = round(2^shift * a_scale / out_scale), b_mult likewise,
//   offset = 2^shift * zp_out - zp_a * a_mult - zp_b * b_mult + 2^(shift - 1)
// with shift the largest (at most kMaxShift) that keeps both multipliers
// within kMaxMultiplier. Every product and sum fits int32, and a (qa, qb)
// pair times (a_mult, b_mult) is one vpmaddwd or vmlal_s16 term, so a SIMD
// add is a handful of instructions per vector. Against the exact real add an
// output moves by under 1/2 step plus 255 * 2^-(shift+1) per input (the
// multipliers' rounding): shift 12 or more for scale ratios up to 4.
struct AddParams {
  static constexpr int kMaxShift = 22;
  static constexpr std::int32_t kMaxMultiplier = 32767;
  std::int32_t a_multiplier = 0, b_multiplier = 0;
  std::int32_t offset = 0;
  int shift = 0;
  std::int32_t output_min = 0, output_max = 255;
};

// Errors: a scale that is not positive and finite, a zero point outside
// [0, 255], an input scale over kMaxMultiplier times the output's.
Result<AddParams> make_add_params(double a_scale, std::int32_t a_zero_point, double b_scale, std::int32_t b_zero_point,
                                  double out_scale, std::int32_t out_zero_point, bool relu);

// The same add with its inputs exchanged: add_u8(swap_add_inputs(p), b, a)
// gives add_u8(p, a, b)'s bytes (the offset is symmetric).
inline AddParams swap_add_inputs(const AddParams& p) {
  AddParams s = p;
  s.a_multiplier = p.b_multiplier;
  s.b_multiplier = p.a_multiplier;
  return s;
}

// out[i] = a[i] (+) b[i] for i < count; out may alias a or b.
void add_u8(Isa isa, const AddParams& params, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
            std::size_t count);

// Float to uint8 with a tensor's scale: q = round(clamp(x * inverse_scale +
// zero_point, 0, max_code)), half up, in float exactly in that order (a
// multiply, then an add: never fused, so every path gives the same bytes).
// NaN gives 0. max_code: 255, or 127 for 7-bit activations.
inline std::uint8_t quantize_u8_value(float x, float inverse_scale, float zero_point, std::uint8_t max_code = 255) {
  float v = x * inverse_scale;
  v = v + zero_point;
  v = v > 0.0f ? v : 0.0f;  // NaN fails the test: 0
  const float top = static_cast<float>(max_code);
  v = v < top ? v : top;
  // Not negative after the clamp, so truncating v + 0.5 rounds half up.
  return static_cast<std::uint8_t>(static_cast<std::int32_t>(v + 0.5f));
}

// out[i] = quantize_u8_value(in[i], inverse_scale, zero_point, max_code) for i < count.
void quantize_u8(Isa isa, float inverse_scale, float zero_point, const float* in, std::uint8_t* out, std::size_t count,
                 std::uint8_t max_code = 255);

// channels planes of `pixels` bytes each to pixels x channels (HWC), the
// network input's layout. out must not overlap planar.
void interleave_u8(Isa isa, const std::uint8_t* planar, std::size_t pixels, std::size_t channels, std::uint8_t* hwc);

// Max pooling; padded taps are ignored (as -infinity), the output keeps the
// input's scale and zero point.
struct PoolShape {
  int in_h = 1, in_w = 1, channels = 1;
  int kernel_h = 1, kernel_w = 1;
  int stride_h = 1, stride_w = 1;
  int pad_top = 0, pad_left = 0, pad_bottom = 0, pad_right = 0;

  int out_h() const { return (in_h + pad_top + pad_bottom - kernel_h) / stride_h + 1; }
  int out_w() const { return (in_w + pad_left + pad_right - kernel_w) / stride_w + 1; }
};

// Positive sizes, padding smaller than the kernel (every window holds at least
// one real tap), an output of at least 1 x 1.
Status check_pool_shape(const PoolShape& shape);

void maxpool_u8(Isa isa, const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);

// Global average pooling of pixels x channels to channels, with ONE rounding
// (half away from zero) of the exact quotient:
//   out[c] = clamp(zp_out + round(sum_p (q[p][c] - zp_in) * M0 / (pixels * 2^(31 - shift))), min, max)
// where (M0, shift) = quantize_multiplier(in_scale / out_scale). With equal
// scales this is zp_out + the mean rounded half away from zero, exactly
// (the convolution's two-step requantisation would round twice).
struct AvgPoolParams {
  int pixels = 1, channels = 1;
  std::int32_t input_zero_point = 0;
  QuantizedMultiplier multiplier;  // in_scale / out_scale (not divided by pixels)
  std::int32_t output_zero_point = 0;
  std::int32_t output_min = 0, output_max = 255;
};

Result<AvgPoolParams> make_global_avgpool_params(int pixels, int channels, double in_scale, std::int32_t in_zero_point,
                                                 double out_scale, std::int32_t out_zero_point);

void global_avgpool_u8(Isa isa, const AvgPoolParams& params, const std::uint8_t* in, std::uint8_t* out);

}  // namespace sparseface
