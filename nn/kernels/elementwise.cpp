#include "nn/kernels/elementwise.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

Error invalid(std::string message) { return Error{ErrorCode::kInvalidArgument, std::move(message)}; }

bool positive_finite(double x) { return x > 0.0 && std::isfinite(x); }
bool valid_zero_point(std::int32_t zp) { return zp >= 0 && zp <= 255; }

}  // namespace

Result<AddParams> make_add_params(double a_scale, std::int32_t a_zero_point, double b_scale, std::int32_t b_zero_point,
                                  double out_scale, std::int32_t out_zero_point, bool relu) {
  if (!positive_finite(a_scale) || !positive_finite(b_scale) || !positive_finite(out_scale)) {
    return invalid("add: scales must be positive and finite");
  }
  if (!valid_zero_point(a_zero_point) || !valid_zero_point(b_zero_point) || !valid_zero_point(out_zero_point)) {
    return invalid("add: zero points must lie in [0, 255]");
  }
  const double ra = a_scale / out_scale, rb = b_scale / out_scale;
  const auto multiplier = [](double ratio, int shift) { return std::llround(std::ldexp(ratio, shift)); };
  int shift = AddParams::kMaxShift;
  while (shift >= 0 && std::max(multiplier(ra, shift), multiplier(rb, shift)) > AddParams::kMaxMultiplier) --shift;
  if (shift < 0) return invalid("add: an input scale is over 32767 times the output scale");
  AddParams p;
  p.shift = shift;
  p.a_multiplier = std::int32_t(multiplier(ra, shift));
  p.b_multiplier = std::int32_t(multiplier(rb, shift));
  p.offset = (out_zero_point << shift) - a_zero_point * p.a_multiplier - b_zero_point * p.b_multiplier +
             (shift > 0 ? 1 << (shift - 1) : 0);
  p.output_min = relu ? out_zero_point : 0;
  p.output_max = 255;
  return p;
}

Status check_pool_shape(const PoolShape& s) {
  if (s.in_h < 1 || s.in_w < 1 || s.channels < 1 || s.kernel_h < 1 || s.kernel_w < 1 || s.stride_h < 1 ||
      s.stride_w < 1) {
    return invalid("pooling sizes and strides must be positive");
  }
  if (s.pad_top < 0 || s.pad_left < 0 || s.pad_bottom < 0 || s.pad_right < 0 || s.pad_top >= s.kernel_h ||
      s.pad_bottom >= s.kernel_h || s.pad_left >= s.kernel_w || s.pad_right >= s.kernel_w) {
    return invalid("pooling padding must be non-negative and smaller than the kernel");
  }
  if (s.in_h > (1 << 15) || s.in_w > (1 << 15) || s.channels > (1 << 15) || s.kernel_h > 64 || s.kernel_w > 64 ||
      s.stride_h > 64 || s.stride_w > 64 || (long long)s.in_h * s.in_w * s.channels > (1LL << 30)) {
    return invalid("pooling shape out of the supported range");
  }
  if (s.in_h + s.pad_top + s.pad_bottom < s.kernel_h || s.in_w + s.pad_left + s.pad_right < s.kernel_w) {
    return invalid("pooling kernel is larger than the padded input");
  }
  return ok_status();
}

Result<AvgPoolParams> make_global_avgpool_params(int pixels, int channels, double in_scale, std::int32_t in_zero_point,
                                                 double out_scale, std::int32_t out_zero_point) {
  // 255 * pixels must fit the int32 sum.
  if (pixels < 1 || pixels > (1 << 23) || channels < 1 || channels > (1 << 15)) {
    return invalid("global average pool: pixels must lie in [1, 2^23] and channels in [1, 2^15]");
  }
  if (!positive_finite(in_scale) || !positive_finite(out_scale)) {
    return invalid("global average pool: scales must be positive and finite");
  }
  if (!valid_zero_point(in_zero_point) || !valid_zero_point(out_zero_point)) {
    return invalid("global average pool: zero points must lie in [0, 255]");
  }
  Result<QuantizedMultiplier> m = quantize_multiplier(in_scale / out_scale);
  if (!m) return m.error();
  AvgPoolParams p;
  p.pixels = pixels;
  p.channels = channels;
  p.input_zero_point = in_zero_point;
  p.multiplier = *m;
  p.output_zero_point = out_zero_point;
  return p;
}

void add_u8(Isa isa, const AddParams& params, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
            std::size_t count) {
  switch (isa) {
#if defined(SPARSEFACE_NN_HAVE_AVX512_VNNI)
    case Isa::avx512_vnni: add_u8_avx512_vnni(params, a, b, out, count); return;
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX2)
    // No dot products in the add: one AVX2 kernel for both ymm paths.
    case Isa::avx2_madd:
    case Isa::avx2_vnni: add_u8_avx2(params, a, b, out, count); return;
#endif
#if defined(SPARSEFACE_NN_HAVE_NEON_DOT)
    case Isa::neon_dot: add_u8_neon_dot(params, a, b, out, count); return;
#endif
    default: add_u8_scalar(params, a, b, out, count); return;
  }
}

void quantize_u8(Isa isa, float inverse_scale, float zero_point, const float* in, std::uint8_t* out, std::size_t count,
                 std::uint8_t max_code) {
  switch (isa) {
#if defined(SPARSEFACE_NN_HAVE_AVX2)
    // Float arithmetic only: the AVX2 kernel serves every x86 SIMD path.
    case Isa::avx512_vnni:
    case Isa::avx2_madd:
    case Isa::avx2_vnni: quantize_u8_avx2(inverse_scale, zero_point, in, out, count, max_code); return;
#endif
    default: quantize_u8_scalar(inverse_scale, zero_point, in, out, count, max_code); return;
  }
}

void interleave_u8(Isa isa, const std::uint8_t* planar, std::size_t pixels, std::size_t channels, std::uint8_t* hwc) {
#if defined(SPARSEFACE_NN_HAVE_AVX2)
  if ((isa == Isa::avx2_madd || isa == Isa::avx2_vnni || isa == Isa::avx512_vnni) && channels == 6 && pixels > 16) {
    interleave6_u8_avx2(planar, pixels, hwc);
    return;
  }
#endif
  (void)isa;
  interleave_u8_scalar(planar, pixels, channels, hwc);
}

// Byte maxima and sums only: the AVX2 kernels serve every x86 SIMD path.
void maxpool_u8(Isa isa, const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out) {
  switch (isa) {
#if defined(SPARSEFACE_NN_HAVE_AVX2)
    case Isa::avx512_vnni:
    case Isa::avx2_madd:
    case Isa::avx2_vnni: maxpool_u8_avx2(shape, in, out); return;
#endif
#if defined(SPARSEFACE_NN_HAVE_NEON_DOT)
    case Isa::neon_dot: maxpool_u8_neon_dot(shape, in, out); return;
#endif
    default: maxpool_u8_scalar(shape, in, out); return;
  }
}

void global_avgpool_u8(Isa isa, const AvgPoolParams& params, const std::uint8_t* in, std::uint8_t* out) {
  switch (isa) {
#if defined(SPARSEFACE_NN_HAVE_AVX2)
    case Isa::avx512_vnni:
    case Isa::avx2_madd:
    case Isa::avx2_vnni: global_avgpool_u8_avx2(params, in, out); return;
#endif
#if defined(SPARSEFACE_NN_HAVE_NEON_DOT)
    case Isa::neon_dot: global_avgpool_u8_neon_dot(params, in, out); return;
#endif
    default: global_avgpool_u8_scalar(params, in, out); return;
  }
}

// The scalar kernel rounds |acc| * M0 / (pixels * 2^k), k = 31 - shift in
// [1, 62], half up, as one 128-bit quotient. Floor division nests exactly
// (floor(floor(T / a) / b) = floor(T / (a b)) for positive integers), so with
// T = |acc| * M0 + pixels * 2^(k - 1) the quotient is (T >> k) / pixels: a
// shift of the 128-bit T, then a 64-bit division, since T >> k is below
// 2^(62 - k) + pixels / 2 + 1 (|acc| * M0 < 2^62, pixels <= 2^23).
std::uint8_t global_avgpool_round(const AvgPoolParams& p, std::int32_t sum) {
  __extension__ typedef unsigned __int128 Uint128;
  const std::int64_t acc = std::int64_t{sum} - std::int64_t{p.input_zero_point} * p.pixels;
  const std::int64_t num = acc * p.multiplier.multiplier;
  const int k = 31 - p.multiplier.shift;
  const std::uint64_t magnitude = num < 0 ? std::uint64_t(-num) : std::uint64_t(num);
  const Uint128 t = Uint128(magnitude) + (Uint128(std::uint64_t(p.pixels)) << (k - 1));
  const std::uint64_t quotient = std::uint64_t(t >> k) / std::uint64_t(p.pixels);
  const std::int64_t v = p.output_zero_point + (num < 0 ? -std::int64_t(quotient) : std::int64_t(quotient));
  return std::uint8_t(std::clamp<std::int64_t>(v, p.output_min, p.output_max));
}

}  // namespace sparseface
