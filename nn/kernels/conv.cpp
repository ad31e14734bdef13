#include "nn/kernels/conv.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <string>

#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {

Error invalid(std::string message) { return Error{ErrorCode::kInvalidArgument, std::move(message)}; }

std::string describe(const ConvShape& s) {
  return std::to_string(s.in_h) + "x" + std::to_string(s.in_w) + "x" + std::to_string(s.in_c) + " -> " +
         std::to_string(s.out_c) + " channels, kernel " + std::to_string(s.kernel_h) + "x" + std::to_string(s.kernel_w);
}

}  // namespace

const char* to_string(DotKernel kernel) {
  switch (kernel) {
    case DotKernel::native: return "native";
    case DotKernel::madd: return "madd";
    case DotKernel::ubsw: return "ubsw";
    case DotKernel::ubsw_s16: return "ubsw-s16";
  }
  return "unknown";
}

int max_abs_weight(std::span<const std::int8_t> weights) {
  int m = 0;
  for (std::int8_t w : weights) m = std::max(m, std::abs(int(w)));
  return m;
}

bool weights_fit_ubsw(std::span<const std::int8_t> weights) { return fits_ubsw(max_abs_weight(weights)); }

Status check_conv_shape(const ConvShape& s) {
  if (s.in_h < 1 || s.in_w < 1 || s.in_c < 1 || s.out_c < 1 || s.kernel_h < 1 || s.kernel_w < 1) {
    return invalid("convolution sizes must be positive (" + describe(s) + ")");
  }
  if (s.stride_h < 1 || s.stride_w < 1 || s.dilation_h < 1 || s.dilation_w < 1) {
    return invalid("convolution strides and dilations must be positive (" + describe(s) + ")");
  }
  if (s.pad_top < 0 || s.pad_left < 0 || s.pad_bottom < 0 || s.pad_right < 0) {
    return invalid("convolution padding must be non-negative (" + describe(s) + ")");
  }
  // Bounds that keep every index product in an int and the tensors under 2 GiB.
  constexpr long long kMaxDim = 1 << 15;
  if (s.in_h > kMaxDim || s.in_w > kMaxDim || s.in_c > kMaxDim || s.out_c > kMaxDim || s.kernel_h > 64 ||
      s.kernel_w > 64 || s.stride_h > 64 || s.stride_w > 64 || s.dilation_h > 64 || s.dilation_w > 64 ||
      s.pad_top > 256 || s.pad_left > 256 || s.pad_bottom > 256 || s.pad_right > 256) {
    return invalid("convolution shape out of the supported range (" + describe(s) + ")");
  }
  const long long span_h = (long long)s.dilation_h * (s.kernel_h - 1) + 1;
  const long long span_w = (long long)s.dilation_w * (s.kernel_w - 1) + 1;
  if (s.pad_top >= span_h || s.pad_bottom >= span_h || s.pad_left >= span_w || s.pad_right >= span_w) {
    return invalid("convolution padding must be smaller than the dilated kernel (" + describe(s) + ")");
  }
  if (s.in_h + s.pad_top + s.pad_bottom < span_h || s.in_w + s.pad_left + s.pad_right < span_w) {
    return invalid("convolution kernel is larger than the padded input (" + describe(s) + ")");
  }
  constexpr long long kMaxElements = std::numeric_limits<int>::max() / 2;
  const long long in_elems = (long long)s.in_h * s.in_w * s.in_c;
  const long long out_elems = (long long)s.out_h() * s.out_w() * s.out_c;
  const long long w_elems = (long long)s.out_c * s.kernel_h * s.kernel_w * s.in_c;
  if (in_elems > kMaxElements || out_elems > kMaxElements || w_elems > kMaxElements) {
    return invalid("convolution tensors too large (" + describe(s) + ")");
  }
  return ok_status();
}

Result<PackedConv> pack_conv(Isa isa, const ConvShape& shape, std::span<const std::int8_t> weights_ohwi,
                             std::span<const std::int32_t> bias, std::int32_t input_zero_point, const Requant& requant,
                             std::int32_t input_max) {
  if (Status s = check_conv_shape(shape); !s) return s.error();
  if (input_max < 1 || input_max > 255) {
    return invalid("largest input code " + std::to_string(input_max) + " is outside [1, 255]");
  }
  if (!isa_available(isa)) {
    return invalid(std::string("int8 kernel path ") + to_string(isa) + " is not available on this CPU/build");
  }
  if (weights_ohwi.size() != shape.weight_count()) {
    return invalid("convolution has " + std::to_string(weights_ohwi.size()) + " weights, the shape needs " +
                   std::to_string(shape.weight_count()));
  }
  if (bias.size() != std::size_t(shape.out_c)) {
    return invalid("convolution has " + std::to_string(bias.size()) + " biases for " + std::to_string(shape.out_c) +
                   " output channels");
  }
  if (input_zero_point < 0 || input_zero_point > input_max) {
    return invalid("input zero point " + std::to_string(input_zero_point) + " is outside [0, " +
                   std::to_string(input_max) + "]");
  }
  if (Status s = check_requant(requant, shape.out_c); !s) return s.error();
  const std::size_t per_channel = std::size_t(shape.kernel_h) * shape.kernel_w * shape.in_c;
  for (int oc = 0; oc < shape.out_c; ++oc) {
    // The accumulator stays exact in int32 when |bias| + 255 * sum |w| fits:
    // every partial sum of every kernel is bounded by that.
    long long bound = std::llabs(bias[std::size_t(oc)]);
    const std::int8_t* w = weights_ohwi.data() + std::size_t(oc) * per_channel;
    for (std::size_t i = 0; i < per_channel; ++i) {
      if (w[i] == -128) {
        return invalid("weight -128 in output channel " + std::to_string(oc) +
                       " (symmetric int8 weights lie in [-127, 127])");
      }
      bound += 255LL * std::abs(int(w[i]));
    }
    if (bound > std::numeric_limits<std::int32_t>::max()) {
      return Error{ErrorCode::kOutOfRange,
                   "output channel " + std::to_string(oc) + " could overflow the int32 accumulator"};
    }
  }

  PackedConv conv;
  conv.isa_ = isa;
  conv.shape_ = shape;
  conv.input_zero_point = input_zero_point;
  conv.input_max = input_max;
  conv.requant = requant;
  switch (isa) {
    case Isa::scalar: pack_conv_scalar(conv, weights_ohwi, bias); break;
#if defined(SPARSEFACE_NN_HAVE_AVX512_VNNI)
    case Isa::avx512_vnni: pack_conv_avx512_vnni(conv, weights_ohwi, bias); break;
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX2_MADD)
    case Isa::avx2_madd: pack_conv_avx2_madd(conv, weights_ohwi, bias); break;
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX2_VNNI)
    case Isa::avx2_vnni: pack_conv_avx2_vnni(conv, weights_ohwi, bias); break;
#endif
#if defined(SPARSEFACE_NN_HAVE_NEON_DOT)
    case Isa::neon_dot: pack_conv_neon_dot(conv, weights_ohwi, bias); break;
#endif
    default: return invalid(std::string("no convolution kernel for ") + to_string(isa));
  }
  return conv;
}

}  // namespace sparseface
