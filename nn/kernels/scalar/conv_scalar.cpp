// The reference convolution: plain loops over the OHWI weights, the
// definition every SIMD kernel is tested against.
#include <cstring>

#include "nn/kernels/conv_packers.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

// With add, each output byte goes through the reference add with skip's
// byte of the same index (input b).
void conv_scalar(const PackedConv& conv, const AddParams* add, const std::uint8_t* in, const std::uint8_t* skip,
                 std::uint8_t* out) {
  const ConvShape& s = conv.shape();
  const int out_h = s.out_h(), out_w = s.out_w();
  const std::int32_t zp = conv.input_zero_point;
  const Requant& rq = conv.requant;
  const std::int8_t* weights = conv.weights.data();
  for (int oh = 0; oh < out_h; ++oh) {
    for (int ow = 0; ow < out_w; ++ow) {
      std::uint8_t* o = out + (std::size_t(oh) * out_w + ow) * s.out_c;
      for (int oc = 0; oc < s.out_c; ++oc) {
        std::int32_t acc = conv.bias[std::size_t(oc)];
        for (int kh = 0; kh < s.kernel_h; ++kh) {
          const int ih = oh * s.stride_h - s.pad_top + kh * s.dilation_h;
          if (ih < 0 || ih >= s.in_h) continue;  // padded taps add (zp - zp) * w = 0
          for (int kw = 0; kw < s.kernel_w; ++kw) {
            const int iw = ow * s.stride_w - s.pad_left + kw * s.dilation_w;
            if (iw < 0 || iw >= s.in_w) continue;
            const std::uint8_t* x = in + (std::size_t(ih) * s.in_w + iw) * s.in_c;
            const std::int8_t* w = weights + ((std::size_t(oc) * s.kernel_h + kh) * s.kernel_w + kw) * s.in_c;
            for (int ic = 0; ic < s.in_c; ++ic) acc += (std::int32_t(x[ic]) - zp) * w[ic];
          }
        }
        const std::uint8_t q =
            requantize_u8(acc, rq.channels[std::size_t(oc)], rq.output_zero_point, rq.output_min, rq.output_max);
        o[oc] = add == nullptr ? q : add_u8_value(*add, q, skip[std::size_t(o - out) + std::size_t(oc)]);
      }
    }
  }
}

void conv_u8_scalar(const PackedConv& conv, const std::uint8_t* in, std::uint8_t* out, std::byte*) {
  conv_scalar(conv, nullptr, in, nullptr, out);
}

void conv_add_u8_scalar(const PackedConv& conv, const AddParams& add, const std::uint8_t* in, const std::uint8_t* skip,
                        std::uint8_t* out, std::byte*) {
  conv_scalar(conv, &add, in, skip, out);
}

}  // namespace

void pack_conv_scalar(PackedConv& conv, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias) {
  conv.weights = AlignedBuffer<std::int8_t>(weights_ohwi.size());
  std::memcpy(conv.weights.data(), weights_ohwi.data(), weights_ohwi.size());
  conv.bias = AlignedBuffer<std::int32_t>(bias.size());
  std::memcpy(conv.bias.data(), bias.data(), bias.size_bytes());
  conv.k_padded = conv.shape().kernel_h * conv.shape().kernel_w * conv.shape().in_c;
  conv.scratch_bytes_ = 0;
  conv.kernel = &conv_u8_scalar;
  conv.kernel_add = &conv_add_u8_scalar;
}

}  // namespace sparseface
