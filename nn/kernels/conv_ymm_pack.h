// Packing for the ymm convolution kernels (conv_ymm_driver.h): the common
// fields, the VNNI byte layout (avx2_vnni, and avx2_madd's vpmaddubsw
// microkernel), and the bias and requantisation lanes. Plain C++ with
// internal linkage, included by each ymm kernel file.
//
// VNNI layout: output channels in blocks of `max_vecs` ymm of 8 channels
// (2, or 4 for avx2-madd's ubsw kernel; the last block has only the ymm it
// needs), and within a block the reduction
// index k = (kh * kernel_w + kw) * in_c + ic in groups of four, each group a
// ymm of 8 channels x 4 bytes: [k/4][ymm][8 channels][4 bytes]. Missing
// channels and k beyond the kernel are zero weights.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "nn/kernels/conv.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {
namespace ymm {

constexpr int kLanes = 8;  // output channels per ymm

// ymm in the block starting at oc0 of blocks of max_vecs ymm: max_vecs, or
// fewer for the last block.
inline int block_vecs(int out_c, int oc0, int max_vecs) {
  return std::min(max_vecs, (out_c - oc0 + kLanes - 1) / kLanes);
}

// The most pixels a ymm tile has (avx2_vnni's one-ymm tiles): the row-tap
// gather slots in scratch.
constexpr int kMaxTilePixels = 12;

// The layout fields every ymm path shares. The reduction is walked as taps
// of tap_bytes (a multiple of 4):
// - in_c % 4 == 0: a tap is one kernel position, in_c bytes, read in place;
// - the stems (in_c 1, 3 or 6) with dilation_w 1, where the kernel asks for
//   it (row_taps): a tap is a whole kernel row, kernel_w * in_c contiguous
//   input bytes padded to a multiple of 4 (the padding reads the next
//   pixel's bytes against zero weights), read in place where the row lies
//   inside the input and gathered at the borders;
// - otherwise im2col: one tap of k bytes padded, every patch gathered.
// Scratch holds gather_pixels patches (im2col) or the border rows' slots
// (row taps); direct layers need none (padded taps add their corrections).
// tap_multiple (4 or 8, the kernel's group of k) pads row taps and im2col
// taps to its multiple; a direct layer keeps in_c, so a kernel of groups of
// 8 takes only those with in_c % 8 == 0 (tap_bytes says).
inline void set_layout(PackedConv& c, int gather_pixels, bool row_taps, int tap_multiple = 4) {
  const ConvShape& s = c.shape();
  const int k = s.kernel_h * s.kernel_w * s.in_c;
  const auto pad = [tap_multiple](int bytes) { return (bytes + tap_multiple - 1) / tap_multiple * tap_multiple; };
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
  c.oc_padded = (s.out_c + kLanes - 1) / kLanes * kLanes;
  c.scratch_bytes_ = c.im2col     ? std::size_t(gather_pixels) * c.k_padded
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

// The weights in the VNNI layout (one byte per weight), blocks of max_vecs
// ymm. set_layout first.
inline void pack_s8_groups(PackedConv& c, std::span<const std::int8_t> weights_ohwi, int max_vecs) {
  const ConvShape& s = c.shape();
  const int block = kLanes * max_vecs;
  std::size_t total = 0;
  for (int oc0 = 0; oc0 < s.out_c; oc0 += block) {
    total += std::size_t(c.k_padded) * block_vecs(s.out_c, oc0, max_vecs) * kLanes;
  }
  c.weights = AlignedBuffer<std::int8_t>(total);
  std::int8_t* dst = c.weights.data();
  for (int oc0 = 0; oc0 < s.out_c; oc0 += block) {
    const int vecs = block_vecs(s.out_c, oc0, max_vecs);
    for (int g = 0; g < c.k_padded / 4; ++g)
      for (int m = 0; m < vecs; ++m)
        for (int lane = 0; lane < kLanes; ++lane)
          for (int j = 0; j < 4; ++j) *dst++ = packed_weight(c, weights_ohwi, oc0 + m * kLanes + lane, g * 4 + j);
  }
}

// bias - zp_in * sum(w) per channel (the kernels then add q * w over every
// tap, padded ones reading zp_in, which is exact: pack_conv bounds every
// partial sum within int32), the requantisation lanes
// [multiplier | right shift | left shift] x oc_padded, and each tap's
// padding correction.
inline void pack_bias_requant(PackedConv& c, std::span<const std::int8_t> weights_ohwi,
                              std::span<const std::int32_t> bias) {
  const ConvShape& s = c.shape();
  const std::size_t k = std::size_t(s.kernel_h) * s.kernel_w * s.in_c;
  c.bias = AlignedBuffer<std::int32_t>(std::size_t(c.oc_padded));
  c.requant_lanes = AlignedBuffer<std::int32_t>(3 * std::size_t(c.oc_padded));
  c.left_shifts = false;
  for (int oc = 0; oc < s.out_c; ++oc) {
    c.bias[std::size_t(oc)] = bias[std::size_t(oc)] - c.input_zero_point * weight_sum(weights_ohwi, k, oc);
    const QuantizedMultiplier q = c.requant.channels[std::size_t(oc)];
    c.requant_lanes[std::size_t(oc)] = q.multiplier;
    c.requant_lanes[std::size_t(c.oc_padded + oc)] = q.shift < 0 ? -q.shift : 0;
    c.requant_lanes[std::size_t(2 * c.oc_padded + oc)] = q.shift > 0 ? q.shift : 0;
    c.left_shifts = c.left_shifts || q.shift > 0;
  }
  // What a padded tap adds (zp_in * w over its weights), for the direct and
  // row-tap kernels to add instead of running the tap (im2col gathers zp_in).
  if (!c.im2col) {
    c.tap_corrections = AlignedBuffer<std::int32_t>(std::size_t(c.taps) * c.oc_padded);
    for (int t = 0; t < c.taps; ++t) {
      for (int oc = 0; oc < c.oc_padded; ++oc) {
        std::int32_t sum = 0;
        for (int r = 0; r < c.tap_bytes; ++r) sum += packed_weight(c, weights_ohwi, oc, t * c.tap_bytes + r);
        c.tap_corrections[std::size_t(t) * c.oc_padded + oc] = c.input_zero_point * sum;
      }
    }
  }
}

}  // namespace ymm
}  // namespace
}  // namespace sparseface
