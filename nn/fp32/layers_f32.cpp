#include "nn/fp32/layers_f32.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace sparseface::nn {

ConvF32 make_conv_f32(const Layer& layer, const Model& model) {
  ConvF32 conv;
  conv.in = model.tensors[layer.inputs[0]];
  conv.out = model.tensors[layer.output];
  conv.window = layer.window;
  conv.relu = layer.relu;
  const Window& w = layer.window;
  conv.direct = w.kernel_h == 1 && w.kernel_w == 1 && w.stride_h == 1 && w.stride_w == 1 && w.pad_top == 0 &&
                w.pad_left == 0 && w.pad_bottom == 0 && w.pad_right == 0;
  const std::size_t k = std::size_t{w.kernel_h} * w.kernel_w * conv.in.c;
  // An im2col block of about 256 KiB stays in L2 while every panel of B
  // passes over it; at least 48 rows, so that deep layers (K = 4608) do not
  // stream their whole weight matrix once per 6 output pixels.
  const std::size_t rows =
      std::max<std::size_t>(8 * kGemmRows, (256u << 10) / (k * sizeof(float)) / kGemmRows * kGemmRows);
  conv.block_rows = std::min<std::size_t>(rows, std::size_t{conv.out.h} * conv.out.w);
  conv.b = pack_gemm_b(std::span(model.weights).subspan(layer.weight_offset, layer.weight_count),
                       std::span(model.weights).subspan(layer.bias_offset, layer.bias_count), conv.out.c, k);
  return conv;
}

std::size_t conv_f32_scratch(const ConvF32& conv) { return conv.direct ? 0 : conv.block_rows * conv.b.k; }

void conv_f32(const ConvF32& conv, const float* in, float* out, float* scratch) {
  const std::size_t pixels = std::size_t{conv.out.h} * conv.out.w;
  const std::size_t oc = conv.out.c;
  if (conv.direct) {
    gemm_f32(in, conv.in.c, pixels, conv.b, conv.relu, out, oc);
    return;
  }
  const Window& w = conv.window;
  const std::size_t ic = conv.in.c;
  const std::size_t k = conv.b.k;
  for (std::size_t p0 = 0; p0 < pixels; p0 += conv.block_rows) {
    const std::size_t rows = std::min(conv.block_rows, pixels - p0);
    for (std::size_t r = 0; r < rows; ++r) {
      const std::size_t p = p0 + r;
      const long oy = static_cast<long>(p / conv.out.w), ox = static_cast<long>(p % conv.out.w);
      float* col = scratch + r * k;
      for (std::uint32_t ky = 0; ky < w.kernel_h; ++ky) {
        const long iy = oy * w.stride_h - static_cast<long>(w.pad_top) + static_cast<long>(ky * w.dilation_h);
        for (std::uint32_t kx = 0; kx < w.kernel_w; ++kx) {
          const long ix = ox * w.stride_w - static_cast<long>(w.pad_left) + static_cast<long>(kx * w.dilation_w);
          if (iy < 0 || iy >= static_cast<long>(conv.in.h) || ix < 0 || ix >= static_cast<long>(conv.in.w))
            std::fill(col, col + ic, 0.0f);
          else
            std::memcpy(col, in + (static_cast<std::size_t>(iy) * conv.in.w + static_cast<std::size_t>(ix)) * ic,
                        ic * sizeof(float));
          col += ic;
        }
      }
    }
    gemm_f32(scratch, k, rows, conv.b, conv.relu, out + p0 * oc, oc);
  }
}

void add_f32(const float* a, const float* b, std::size_t n, bool relu, float* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const float v = a[i] + b[i];
    out[i] = relu ? std::max(v, 0.0f) : v;
  }
}

namespace {

// Calls f(iy, ix) for the taps of output (oy, ox) that lie inside the input.
template <typename F>
void for_taps(const TensorShape& in, const Window& w, std::size_t oy, std::size_t ox, F f) {
  const long y0 = static_cast<long>(oy * w.stride_h) - static_cast<long>(w.pad_top);
  const long x0 = static_cast<long>(ox * w.stride_w) - static_cast<long>(w.pad_left);
  for (long iy = std::max(0L, y0); iy < std::min<long>(y0 + w.kernel_h, in.h); ++iy)
    for (long ix = std::max(0L, x0); ix < std::min<long>(x0 + w.kernel_w, in.w); ++ix)
      f(static_cast<std::size_t>(iy), static_cast<std::size_t>(ix));
}

}  // namespace

void max_pool_f32(const TensorShape& in, const TensorShape& out, const Window& w, const float* x, float* y) {
  const std::size_t c = in.c;
  for (std::size_t oy = 0; oy < out.h; ++oy)
    for (std::size_t ox = 0; ox < out.w; ++ox) {
      float* dst = y + (oy * out.w + ox) * c;
      std::fill(dst, dst + c, -std::numeric_limits<float>::infinity());
      for_taps(in, w, oy, ox, [&](std::size_t iy, std::size_t ix) {
        const float* src = x + (iy * in.w + ix) * c;
        for (std::size_t ch = 0; ch < c; ++ch) dst[ch] = std::max(dst[ch], src[ch]);
      });
    }
}

void avg_pool_f32(const TensorShape& in, const TensorShape& out, const Window& w, bool count_include_pad,
                  const float* x, float* y) {
  const std::size_t c = in.c;
  for (std::size_t oy = 0; oy < out.h; ++oy)
    for (std::size_t ox = 0; ox < out.w; ++ox) {
      float* dst = y + (oy * out.w + ox) * c;
      std::fill(dst, dst + c, 0.0f);
      std::size_t taps = 0;
      for_taps(in, w, oy, ox, [&](std::size_t iy, std::size_t ix) {
        const float* src = x + (iy * in.w + ix) * c;
        for (std::size_t ch = 0; ch < c; ++ch) dst[ch] += src[ch];
        ++taps;
      });
      // PyTorch's divisor with count_include_pad: the window clipped to the
      // padded input, padding included.
      std::size_t divisor = taps;
      if (count_include_pad) {
        const long y0 = static_cast<long>(oy * w.stride_h) - static_cast<long>(w.pad_top);
        const long x0 = static_cast<long>(ox * w.stride_w) - static_cast<long>(w.pad_left);
        const long y1 = std::min<long>(y0 + w.kernel_h, static_cast<long>(in.h + w.pad_bottom));
        const long x1 = std::min<long>(x0 + w.kernel_w, static_cast<long>(in.w + w.pad_right));
        divisor = static_cast<std::size_t>((y1 - y0) * (x1 - x0));
      }
      const float inv = 1.0f / static_cast<float>(divisor);
      for (std::size_t ch = 0; ch < c; ++ch) dst[ch] *= inv;
    }
}

void global_avg_pool_f32(const TensorShape& in, const float* x, float* y) {
  const std::size_t pixels = std::size_t{in.h} * in.w;
  std::fill(y, y + in.c, 0.0f);
  for (std::size_t p = 0; p < pixels; ++p)
    for (std::size_t ch = 0; ch < in.c; ++ch) y[ch] += x[p * in.c + ch];
  const float inv = 1.0f / static_cast<float>(pixels);
  for (std::size_t ch = 0; ch < in.c; ++ch) y[ch] *= inv;
}

void l2_normalize_f32(std::size_t n, float eps, const float* x, float* y) {
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += double{x[i]} * double{x[i]};
  const float norm = std::max(static_cast<float>(std::sqrt(sum)), eps);
  for (std::size_t i = 0; i < n; ++i) y[i] = x[i] / norm;
}

}  // namespace sparseface::nn
