// Max pooling and global average pooling 16 channels a step, equal to
// maxpool_u8_scalar and global_avgpool_u8_scalar (the AVX2 kernels' twin:
// avx2/pool_avx2.cpp says why they exist).
#include <arm_neon.h>

#include <algorithm>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {

void maxpool_u8_neon_dot(const PoolShape& s, const std::uint8_t* in, std::uint8_t* out) {
  const std::size_t c = std::size_t(s.channels), row_stride = std::size_t(s.in_w) * c;
  // Every byte is at least 0: starting from 0 gives the maximum over the real taps.
  for_each_pool_window(s, in, out, [&](std::uint8_t* o, const std::uint8_t* first, int rows, int cols) {
    std::size_t ch = 0;
    for (; ch + 16 <= c; ch += 16) {
      uint8x16_t m = vdupq_n_u8(0);
      for (int r = 0; r < rows; ++r) {
        const std::uint8_t* x = first + std::size_t(r) * row_stride + ch;
        for (int k = 0; k < cols; ++k) m = vmaxq_u8(m, vld1q_u8(x + std::size_t(k) * c));
      }
      vst1q_u8(o + ch, m);
    }
    for (; ch < c; ++ch) {
      std::uint8_t m = 0;
      for (int r = 0; r < rows; ++r)
        for (int k = 0; k < cols; ++k) m = std::max(m, first[std::size_t(r) * row_stride + std::size_t(k) * c + ch]);
      o[ch] = m;
    }
  });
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
