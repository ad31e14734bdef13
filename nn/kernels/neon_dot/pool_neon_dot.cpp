// Max pooling and global average pooling 16 channels a step, equal to
// maxpool_u8_scalar and global_avgpool_u8_scalar (the AVX2 kernels' twin:
// avx2/pool_avx2.cpp says why they exist).
#include <arm_neon.h>

#include <algorithm>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {

void maxpool_u8_neon_dot(const PoolShape& s, const std::uint8_t* in, std::uint8_t* out) {
  const int out_h = s.out_h(), out_w = s.out_w();
  const std::size_t c = std::size_t(s.channels), row_stride = std::size_t(s.in_w) * c;
  for (int oh = 0; oh < out_h; ++oh) {
    const int h0 = std::max(oh * s.stride_h - s.pad_top, 0);
    const int h1 = std::min(oh * s.stride_h - s.pad_top + s.kernel_h, s.in_h);
    std::uint8_t* o = out + std::size_t(oh) * out_w * c;
    for (int ow = 0; ow < out_w; ++ow, o += c) {
      const int w0 = std::max(ow * s.stride_w - s.pad_left, 0);
      const int w1 = std::min(ow * s.stride_w - s.pad_left + s.kernel_w, s.in_w);
      const std::uint8_t* first = in + std::size_t(h0) * row_stride + std::size_t(w0) * c;
      // Every byte is at least 0: starting from 0 gives the maximum over the
      // real taps (check_pool_shape leaves at least one in every window).
      std::size_t ch = 0;
      for (; ch + 16 <= c; ch += 16) {
        uint8x16_t m = vdupq_n_u8(0);
        for (int r = h0; r < h1; ++r) {
          const std::uint8_t* x = first + std::size_t(r - h0) * row_stride + ch;
          for (int k = w0; k < w1; ++k) m = vmaxq_u8(m, vld1q_u8(x + std::size_t(k - w0) * c));
        }
        vst1q_u8(o + ch, m);
      }
      for (; ch < c; ++ch) {
        std::uint8_t m = 0;
        for (int r = h0; r < h1; ++r)
          for (int k = w0; k < w1; ++k) m = std::max(m, first[std::size_t(r - h0) * row_stride + std::size_t(k - w0) * c + ch]);
        o[ch] = m;
      }
    }
  }
}

void global_avgpool_u8_neon_dot(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out) {
  const std::size_t c = std::size_t(p.channels);
  std::size_t ch = 0;
  for (; ch + 16 <= c; ch += 16) {
    uint32x4_t acc[4] = {vdupq_n_u32(0), vdupq_n_u32(0), vdupq_n_u32(0), vdupq_n_u32(0)};
    const std::uint8_t* x = in + ch;
    for (int i = 0; i < p.pixels; ++i, x += c) {
      const uint8x16_t v = vld1q_u8(x);
      const uint16x8_t lo = vmovl_u8(vget_low_u8(v)), hi = vmovl_u8(vget_high_u8(v));
      acc[0] = vaddw_u16(acc[0], vget_low_u16(lo));
      acc[1] = vaddw_u16(acc[1], vget_high_u16(lo));
      acc[2] = vaddw_u16(acc[2], vget_low_u16(hi));
      acc[3] = vaddw_u16(acc[3], vget_high_u16(hi));
    }
    std::uint32_t sums[16];
    for (int v = 0; v < 4; ++v) vst1q_u32(sums + 4 * v, acc[v]);
    // 255 * pixels fits int32 (make_global_avgpool_params), so the sums do.
    for (int j = 0; j < 16; ++j) out[ch + std::size_t(j)] = global_avgpool_round(p, std::int32_t(sums[j]));
  }
  for (; ch < c; ++ch) {
    std::int32_t sum = 0;
    for (int i = 0; i < p.pixels; ++i) sum += in[std::size_t(i) * c + ch];
    out[ch] = global_avgpool_round(p, sum);
  }
}

}  // namespace sparseface
