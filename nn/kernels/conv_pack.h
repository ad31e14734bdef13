// Packing for the SIMD convolution kernels (conv_driver.h), shared by every
// ISA: the layout fields, the VNNI byte layout, the bias with the zero point
// folded in and each tap's padding correction. Templated on the
// microkernel's traits (its lanes, block, group of k and input offset; the
// concept is in conv_driver.h). Plain C++ with internal linkage, included by
// each ISA's kernel file. The requantisation lanes are the ISA's own (its
// microkernel reads them): avx2/conv_tile_avx2.h, the avx512_vnni and
// neon_dot kernel files.
//
// VNNI layout: output channels in blocks of K::kBlockVecs vectors of
// K::kLanes channels (the last block has only the vectors it needs), and
// within a block the reduction index k = (kh * kernel_w + kw) * in_c + ic in
// groups of four, each group a vector of kLanes channels x 4 bytes:
// [k/4][vector][kLanes channels][4 bytes]. Missing channels and k beyond the
// kernel are zero weights.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "nn/kernels/conv.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {
namespace conv {

// Vectors in the block starting at oc0 of blocks of max_vecs vectors of
// `lanes` channels: max_vecs, or fewer for the last block.
inline int block_vecs(int out_c, int oc0, int max_vecs, int lanes) {
  return std::min(max_vecs, (out_c - oc0 + lanes - 1) / lanes);
}

// The most pixels a tile has (every microkernel's one-vector tiles): the
// row-tap gather slots in scratch.
constexpr int kMaxTilePixels = 12;

// The layout fields. The reduction is walked as taps of tap_bytes (a
// multiple of 4):
// - in_c % 4 == 0: a tap is one kernel position, in_c bytes, read in place;
// - the stems (in_c 1, 3 or 6) with dilation_w 1, where the kernel asks for
//   it (row_taps): a tap is a whole kernel row, kernel_w * in_c contiguous
//   input bytes padded to a multiple of 4 (the padding reads the next
//   pixel's bytes against zero weights), read in place where the row lies
//   inside the input and gathered at the borders;
// - otherwise im2col: one tap of k bytes padded, every patch gathered.
// Scratch holds K::kGatherPixels patches (im2col) or the border rows' slots
// (row taps); direct layers need none (padded taps add their corrections).
// Row taps and im2col taps are padded to K::kGroupK (4 or 8); a direct layer
// keeps in_c, so a kernel of groups of 8 takes only those with in_c % 8 == 0
// (tap_bytes says).
template <class K>
void set_layout(PackedConv& c, bool row_taps) {
  const ConvShape& s = c.shape();
  const int k = s.kernel_h * s.kernel_w * s.in_c;
  const auto pad = [](int bytes) { return (bytes + K::kGroupK - 1) / K::kGroupK * K::kGroupK; };
  c.row_taps = row_taps && s.in_c % 4 != 0 && s.dilation_w == 1;
  c.im2col = s.in_c % 4 != 0 && !c.row_taps;
  if (c.row_taps) {
    c.taps = s.kernel_h;
    c.tap_bytes = pad(s.kernel_w * s.in_c);
  } else if (c.im2col) {
    c.taps = 1;
    c.tap_bytes = pad(k);
  } else {
    c.taps = s.kernel_h * s.kernel_w;
    c.tap_bytes = s.in_c;
  }
  c.k_padded = c.taps * c.tap_bytes;
  c.oc_padded = (s.out_c + K::kLanes - 1) / K::kLanes * K::kLanes;
  c.block_vecs = K::kBlockVecs;
  c.scratch_bytes_ = c.im2col     ? std::size_t(K::kGatherPixels) * c.k_padded
                     : c.row_taps ? std::size_t(kMaxTilePixels) * c.tap_bytes
                                  : 0;
}

// Channel oc's weight at packed reduction index kk (tap kk / tap_bytes,
// byte kk % tap_bytes of it), 0 for the padding. set_layout first.
inline std::int8_t packed_weight(const PackedConv& c, std::span<const std::int8_t> weights_ohwi, int oc, int kk) {
  const ConvShape& s = c.shape();
  const int k = s.kernel_h * s.kernel_w * s.in_c;
  if (oc >= s.out_c) return 0;
  const int run = c.row_taps ? s.kernel_w * s.in_c : c.im2col ? k : s.in_c;
  const int tap = kk / c.tap_bytes, r = kk % c.tap_bytes;
  return r < run ? weights_ohwi[std::size_t(oc) * k + std::size_t(tap) * run + r] : std::int8_t{0};
}

// The weights in the VNNI layout (one byte per weight). set_layout first.
template <class K>
void pack_s8_groups(PackedConv& c, std::span<const std::int8_t> weights_ohwi) {
  const ConvShape& s = c.shape();
  constexpr int kBlock = K::kLanes * K::kBlockVecs;
  std::size_t total = 0;
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    total += std::size_t(c.k_padded) * block_vecs(s.out_c, oc0, K::kBlockVecs, K::kLanes) * K::kLanes;
  }
  c.weights = AlignedBuffer<std::int8_t>(total);
  std::int8_t* dst = c.weights.data();
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    const int vecs = block_vecs(s.out_c, oc0, K::kBlockVecs, K::kLanes);
    for (int g = 0; g < c.k_padded / 4; ++g)
      for (int m = 0; m < vecs; ++m)
        for (int lane = 0; lane < K::kLanes; ++lane)
          for (int j = 0; j < 4; ++j) *dst++ = packed_weight(c, weights_ohwi, oc0 + m * K::kLanes + lane, g * 4 + j);
  }
}

// The microkernel sums (q - K::kInputOffset) * w (0 for u8 x s8 products,
// 128 where inputs enter as signed bytes), so the bias is
// bias - (zp_in - offset) * sum(w) per channel: the kernels then add every
// tap, padded ones reading zp_in, which is exact (pack_conv bounds every
// partial sum within int32). For the direct and row-tap kernels each tap's
// padding correction, (zp_in - offset) * the sum of its weights, which a tile
// adds instead of running a tap in the padding (im2col gathers zp_in), and a
// tap's bytes of zp_in for the tiles that run such a tap whole. Also
// left_shifts. set_layout first.
template <class K>
void pack_bias(PackedConv& c, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias) {
  const ConvShape& s = c.shape();
  const std::size_t k = std::size_t(s.kernel_h) * s.kernel_w * s.in_c;
  const std::int32_t zp = c.input_zero_point - K::kInputOffset;
  c.bias = AlignedBuffer<std::int32_t>(std::size_t(c.oc_padded));
  c.left_shifts = false;
  for (int oc = 0; oc < s.out_c; ++oc) {
    c.bias[std::size_t(oc)] = bias[std::size_t(oc)] - zp * weight_sum(weights_ohwi, k, oc);
    c.left_shifts = c.left_shifts || c.requant.channels[std::size_t(oc)].shift > 0;
  }
  if (!c.im2col) {
    c.zp_row = AlignedBuffer<std::uint8_t>(std::size_t(c.tap_bytes));
    std::memset(c.zp_row.data(), c.input_zero_point, c.zp_row.size());
    c.tap_corrections = AlignedBuffer<std::int32_t>(std::size_t(c.taps) * c.oc_padded);
    for (int t = 0; t < c.taps; ++t) {
      for (int oc = 0; oc < c.oc_padded; ++oc) {
        std::int32_t sum = 0;
        for (int r = 0; r < c.tap_bytes; ++r) sum += packed_weight(c, weights_ohwi, oc, t * c.tap_bytes + r);
        c.tap_corrections[std::size_t(t) * c.oc_padded + oc] = zp * sum;
      }
    }
  }
}

}  // namespace conv
}  // namespace
}  // namespace sparseface
