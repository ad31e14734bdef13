// Internal: the per-Isa elementwise and pooling kernels behind
// elementwise.h's dispatchers. Only those built into this binary exist.
#pragma once

#include <cstddef>
#include <cstdint>

#include "nn/kernels/elementwise.h"

namespace sparseface {

// One byte of the reference add: the definition add_u8_scalar and the
// scalar convolution's fused add (conv_scalar.cpp) share.
std::uint8_t add_u8_value(const AddParams& p, std::uint8_t a, std::uint8_t b);
void add_u8_scalar(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                   std::size_t count);
void add_u8_avx512_vnni(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                        std::size_t count);
// avx2/: plain AVX2, shared by Isa::avx2_madd and Isa::avx2_vnni.
void add_u8_avx2(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                 std::size_t count);
void add_u8_neon_dot(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                     std::size_t count);

void quantize_u8_scalar(float inverse_scale, float zero_point, const float* in, std::uint8_t* out, std::size_t count,
                        std::uint8_t max_code);
void quantize_u8_avx2(float inverse_scale, float zero_point, const float* in, std::uint8_t* out, std::size_t count,
                      std::uint8_t max_code);

void interleave_u8_scalar(const std::uint8_t* planar, std::size_t pixels, std::size_t channels, std::uint8_t* hwc);
// Six planes (DRNet's input) with SSSE3 byte shuffles; pixels at least 17.
void interleave6_u8_avx2(const std::uint8_t* planar, std::size_t pixels, std::uint8_t* hwc);

// Every max-pooling window of s, in output order: fn(out, first, rows, cols)
// with out the window's output pixel (channels bytes), first its top-left real
// tap and rows x cols its real taps (padding clipped; at least one each, by
// check_pool_shape), taps in_w * channels and channels bytes apart. A
// template, so each kernel's file instantiates its own copy with its own -m
// flags (its lambda's type is its own).
template <typename Fn>
inline void for_each_pool_window(const PoolShape& s, const std::uint8_t* in, std::uint8_t* out, Fn&& fn) {
  const int out_h = s.out_h(), out_w = s.out_w();
  const std::size_t c = static_cast<std::size_t>(s.channels), row_stride = static_cast<std::size_t>(s.in_w) * c;
  for (int oh = 0; oh < out_h; ++oh) {
    const int h0 = oh * s.stride_h - s.pad_top < 0 ? 0 : oh * s.stride_h - s.pad_top;
    const int h_end = oh * s.stride_h - s.pad_top + s.kernel_h;
    const int h1 = h_end < s.in_h ? h_end : s.in_h;
    std::uint8_t* o = out + static_cast<std::size_t>(oh) * static_cast<std::size_t>(out_w) * c;
    for (int ow = 0; ow < out_w; ++ow, o += c) {
      const int w0 = ow * s.stride_w - s.pad_left < 0 ? 0 : ow * s.stride_w - s.pad_left;
      const int w_end = ow * s.stride_w - s.pad_left + s.kernel_w;
      const int w1 = w_end < s.in_w ? w_end : s.in_w;
      fn(o, in + static_cast<std::size_t>(h0) * row_stride + static_cast<std::size_t>(w0) * c, h1 - h0, w1 - w0);
    }
  }
}

void maxpool_u8_scalar(const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);
void global_avgpool_u8_scalar(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out);
// avx2/: 32 channels a step, for every x86 SIMD path.
void maxpool_u8_avx2(const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);
void global_avgpool_u8_avx2(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out);
void maxpool_u8_neon_dot(const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);
void global_avgpool_u8_neon_dot(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out);

// One channel's output from its sum of pixels bytes, equal to the scalar
// kernel's 128-bit quotient but with a 64-bit division: the SIMD kernels'
// finishing step. Out of line in the baseline-built elementwise.cpp, so that
// no ISA's -m flags reach the scalar path through a shared inline copy.
std::uint8_t global_avgpool_round(const AvgPoolParams& p, std::int32_t sum);

}  // namespace sparseface
