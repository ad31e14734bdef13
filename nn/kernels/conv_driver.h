// The tiling driver of every SIMD convolution path (avx512_vnni, avx2_vnni,
// avx2_madd's three microkernels, neon_dot), as XNNPACK splits it: the
// driver owns the loops, a microkernel computes one tile. Output channels in
// blocks of K::kBlockVecs vectors (the last block has only the vectors it
// needs), tiles of N pixels x M vectors held in N*M accumulators; in place
// for in_c % 4 == 0, and for the stems either whole kernel rows in place
// (row taps, gathered at the borders) or im2col (conv_pack.h's set_layout);
// padded taps are skipped (their (zp_in - offset) * w added from
// tap_corrections), the zero point folded into the bias. What differs
// between the ISAs is the microkernel K, the template parameter:
//
//   struct K {
//     using Vec;                               // a vector of int32 accumulators
//     static constexpr int kLanes;             // int32 lanes (output channels) per Vec
//     static constexpr int kBlockVecs;         // Vecs per output-channel block (2, 3 or 4)
//     static constexpr int kGroupK;            // k per group: 4, or 8 (tap_bytes a multiple of it)
//     static constexpr int kGroupVecBytes;     // packed weight bytes per group and Vec
//     static constexpr int kGatherPixels;      // im2col rows gathered at once (a multiple of every tile)
//     static constexpr int kInputOffset;       // the dot products sum (q - kInputOffset) * w
//     static constexpr bool kWholeTileAtBorders;  // a tap most of the tile's pixels see runs whole (below)
//     static constexpr int tile_pixels(int m); // N for M Vecs of channels
//     static Vec load_i32(const std::int32_t* p);  // kLanes int32, any alignment
//     static Vec add_i32(Vec a, Vec b);
//     template <int N, int M>                  // a[n][m] += x[n][k..k+kGroupK-1] . w[m] (one
//     static void group(Vec (&a)[N][M],        // group; w: that group's packed weights, M *
//                       const std::uint8_t* const (&x)[N], const std::int8_t* w, int k);
//     template <int M> struct Epilogue {       // one block's requantisation and store
//       Epilogue(const PackedConv& c, int oc0);
//       template <bool kLeftShifts>            // one pixel's M Vecs to its out_c - oc0 bytes
//       void store(const Vec (&acc)[M], std::uint8_t* out) const;  // (at most M * kLanes)
//     };
//     using AddLanes;                          // the residual add's constants (conv_add_u8)
//     static AddLanes make_add_lanes(const AddParams& p);
//     template <int M> struct AddEpilogue : Epilogue<M> {  // Epilogue's requantisation, then
//       AddEpilogue(const PackedConv& c, int oc0);         // the add of those codes (input a)
//       template <bool kLeftShifts>            // and skip's (input b) for the same
//       void store_add(const Vec (&acc)[M], const AddLanes& add,  // channels: the add's
//                      const std::uint8_t* skip, std::uint8_t* out) const;  // bytes to out
//     };
//   };
//
// Microkernels are named by operation, full-block tile and ISA:
// QU8ConvTile<N>x<channels>c<kGroupK><Isa> (nn/kernels/README.md).
//
// Internal linkage (as conv_gather.h): each ISA's kernel file compiles its
// own copy with its own -m flags, so no instruction of one ISA reaches a
// caller of another.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>

#include "nn/kernels/conv.h"
#include "nn/kernels/conv_gather.h"
#include "nn/kernels/conv_pack.h"

namespace sparseface {
namespace {
namespace conv {

// A pixel's four input bytes of one group, for the microkernels' broadcasts.
inline std::uint32_t load_u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// Runs body(a) on a local copy `a` of the tile: on acc itself (the
// caller's array) GCC 12 stores every accumulator back to the stack each
// group. The body runs every tap and group of the tile, so the accumulators
// stay in registers from the bias to the requantisation.
template <class Vec, int N, int M, class Body>
inline void with_local_tile(Vec (&acc)[N][M], Body&& body) {
  Vec a[N][M];
#pragma GCC unroll 12
  for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) a[n][m] = acc[n][m];
  body(a);
#pragma GCC unroll 12
  for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) acc[n][m] = a[n][m];
}

// One block of M vectors of output channels starting at oc0, over the pixels
// [p_begin, p_end). In im2col mode `cols` holds those pixels' patches; in
// row-tap mode it is room for one gathered row per tile pixel.
// With kAdd, the residual add (add, skip) is fused into the epilogue.
template <class K, int M, bool kLeftShifts, bool kAdd>
void conv_block(const PackedConv& c, const typename K::AddLanes* add, const std::uint8_t* in, const std::uint8_t* skip,
                std::uint8_t* out, const std::uint8_t* cols, int oc0, const std::int8_t* w_block, int p_begin,
                int p_end) {
  using Vec = typename K::Vec;
  constexpr int N = K::tile_pixels(M);
  const ConvShape& s = c.shape();
  const int out_w = s.out_w();
  static_assert(N <= kMaxTilePixels, "a row-tap gather slot per tile pixel");
  const int groups_per_tap = c.tap_bytes / K::kGroupK;
  const std::size_t tap_stride = std::size_t(groups_per_tap) * M * K::kGroupVecBytes;
  // The last tap's offset from a pixel's top-left input position.
  const int kh_reach = (s.kernel_h - 1) * s.dilation_h, kw_reach = (s.kernel_w - 1) * s.dilation_w;
  const int taps_w = c.row_taps ? 1 : s.kernel_w;  // taps per kernel row
  const std::size_t input_size = s.input_size();
  // Row taps: the kernel row at input row ih (inside) for the pixel whose
  // window starts at column iw0: in place when all of it and its read of
  // tap_bytes lie inside, else gathered into slot n of `cols` (scratch).
  // Fixed-size moves only (conv_gather.h): a library call here would make
  // the compiler keep the tile's accumulators in memory.
  auto row_tap = [&](int ih, int iw0, int n) -> const std::uint8_t* {
    const std::size_t start = std::size_t(ih) * s.in_w * s.in_c;
    if (iw0 >= 0 && iw0 + s.kernel_w <= s.in_w &&
        start + std::size_t(iw0) * s.in_c + std::size_t(c.tap_bytes) <= input_size) {
      return in + start + std::size_t(iw0) * s.in_c;
    }
    // The columns inside, [kw_lo, kw_hi), are one contiguous run (row taps
    // have dilation_w 1); zp_in before it and after it to tap_bytes.
    std::uint8_t* slot = const_cast<std::uint8_t*>(cols) + std::size_t(n) * c.tap_bytes;
    const std::uint8_t zp = std::uint8_t(c.input_zero_point);
    const int kw_lo = std::max(0, -iw0), kw_hi = std::max(kw_lo, std::min(s.kernel_w, s.in_w - iw0));
    const std::size_t lo = std::size_t(kw_lo) * s.in_c, hi = std::size_t(kw_hi) * s.in_c;
    fill_run(slot, zp, lo);
    copy_run(slot + lo, in + start + std::size_t(iw0 + kw_lo) * s.in_c, hi - lo);
    fill_run(slot + hi, zp, std::size_t(c.tap_bytes) - hi);
    return slot;
  };

  Vec bias[M];
  for (int m = 0; m < M; ++m) bias[m] = K::load_i32(c.bias.data() + oc0 + m * K::kLanes);
  using Epilogue = std::conditional_t<kAdd, typename K::template AddEpilogue<M>, typename K::template Epilogue<M>>;
  const Epilogue epilogue(c, oc0);

  // The tile's first output pixel as (row, column), stepped from tile to
  // tile (no integer divisions per tile).
  int tile_oh = p_begin / out_w, tile_ow = p_begin % out_w;
  for (int p0 = p_begin; p0 < p_end; p0 += N) {
    const int count = std::min(N, p_end - p0);
    int ih0[N], iw0[N];  // the tile's top-left input positions
    int oh = tile_oh, ow = tile_ow;
    for (int n = 0; n < N; ++n) {
      ih0[n] = oh * s.stride_h - s.pad_top;
      iw0[n] = ow * s.stride_w - s.pad_left;
      if (n + 1 < count && ++ow == out_w) {  // the tail repeats the last pixel, unstored
        ow = 0;
        ++oh;
      }
    }
    tile_ow += N;
    while (tile_ow >= out_w) {
      tile_ow -= out_w;
      ++tile_oh;
    }
    Vec acc[N][M];
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) acc[n][m] = bias[m];

    constexpr std::size_t kGroupBytes = std::size_t(M) * K::kGroupVecBytes;
    with_local_tile(acc, [&](Vec(&a)[N][M]) {
      if (c.im2col) {
        const std::uint8_t* x[N];
        for (int n = 0; n < N; ++n) {
          x[n] = cols + std::size_t(p0 + std::min(n, count - 1) - p_begin) * c.k_padded;
        }
        for (int g = 0; g < groups_per_tap; ++g)
          K::template group<N, M>(a, x, w_block + g * kGroupBytes, K::kGroupK * g);
        return;
      }
      // Every tap of every pixel inside the input, and (row taps) every row's
      // read of tap_bytes within the tensor (most tiles of a large map): the
      // taps' pointers are the pixels' top-left plus one offset per tap,
      // with no bounds tests.
      bool interior = true;
      for (int n = 0; n < N; ++n) {
        interior = interior && ih0[n] >= 0 && iw0[n] >= 0 && ih0[n] + kh_reach < s.in_h && iw0[n] + kw_reach < s.in_w;
      }
      if (interior && c.row_taps) {
        // The furthest read: the last pixel's last row (pixels only move forward).
        const std::size_t last = (std::size_t(ih0[N - 1] + kh_reach) * s.in_w + iw0[N - 1]) * s.in_c;
        interior = last + std::size_t(c.tap_bytes) <= input_size;
      }
      if (interior) {
        const std::uint8_t* x0[N];
        for (int n = 0; n < N; ++n) x0[n] = in + (std::size_t(ih0[n]) * s.in_w + iw0[n]) * s.in_c;
        const std::int8_t* w = w_block;
        for (int kh = 0; kh < s.kernel_h; ++kh) {
          const std::size_t row = std::size_t(kh) * s.dilation_h * s.in_w * s.in_c;
          for (int kw = 0; kw < taps_w; ++kw, w += tap_stride) {
            const std::size_t offset = row + std::size_t(kw) * s.dilation_w * s.in_c;
            const std::uint8_t* x[N];
            for (int n = 0; n < N; ++n) x[n] = x0[n] + offset;
            for (int g = 0; g < groups_per_tap; ++g) K::template group<N, M>(a, x, w + g * kGroupBytes, K::kGroupK * g);
          }
        }
        return;
      }
      // A tap that lies in the padding for a pixel adds (zp_in - offset) * w
      // there, which is that tap's correction (pack_bias): the inside pixels
      // run one-pixel tiles and the others add it. Where the microkernel
      // accumulates in the dot product itself (vpdpbusd, sdot: one pixel's
      // M chains cannot hide its latency), a tap that most of the tile's
      // pixels see runs the whole tile instead, the others reading the
      // packed row of zp_in (the same sum). A row tap is in the padding when
      // its row is; one that crosses the left or right border is gathered
      // into the pixel's slot in scratch (zp_in outside).
      const std::int8_t* w = w_block;
      const std::int32_t* correction = c.tap_corrections.data() + oc0;
      const std::uint8_t* const zp_row = c.zp_row.data();
      for (int kh = 0; kh < s.kernel_h; ++kh) {
        for (int kw = 0; kw < taps_w; ++kw, w += tap_stride, correction += c.oc_padded) {
          const std::uint8_t* x[N];
          bool inside[N];
          int inside_count = 0;
#pragma GCC unroll 12
          for (int n = 0; n < N; ++n) {
            const int ih = ih0[n] + kh * s.dilation_h, iw = iw0[n] + kw * s.dilation_w;
            if (!c.row_taps) {
              inside[n] = unsigned(ih) < unsigned(s.in_h) && unsigned(iw) < unsigned(s.in_w);
              x[n] = inside[n] ? in + (std::size_t(ih) * s.in_w + iw) * s.in_c : nullptr;
            } else {
              inside[n] = unsigned(ih) < unsigned(s.in_h);
              x[n] = inside[n] ? row_tap(ih, iw0[n], n) : nullptr;
            }
            inside_count += inside[n];
          }
          if (inside_count == N || (K::kWholeTileAtBorders && 2 * inside_count > N)) {
#pragma GCC unroll 12
            for (int n = 0; n < N; ++n) x[n] = inside[n] ? x[n] : zp_row;
            for (int g = 0; g < groups_per_tap; ++g) K::template group<N, M>(a, x, w + g * kGroupBytes, K::kGroupK * g);
            continue;
          }
#pragma GCC unroll 12
          for (int n = 0; n < N; ++n) {
            if (inside[n]) {
              // One pixel alone (the others of the tile are in the padding).
              const std::uint8_t* const x1[1] = {x[n]};
              Vec one[1][M];
#pragma GCC unroll 4
              for (int m = 0; m < M; ++m) one[0][m] = a[n][m];
              for (int g = 0; g < groups_per_tap; ++g)
                K::template group<1, M>(one, x1, w + g * kGroupBytes, K::kGroupK * g);
#pragma GCC unroll 4
              for (int m = 0; m < M; ++m) a[n][m] = one[0][m];
            } else {
#pragma GCC unroll 4
              for (int m = 0; m < M; ++m) a[n][m] = K::add_i32(a[n][m], K::load_i32(correction + m * K::kLanes));
            }
          }
        }
      }
    });

    // Constant trip counts everywhere acc is indexed (here a test, not a
    // shorter loop) let the compiler keep the whole tile in registers.
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      if (n >= count) break;
      const std::size_t at = std::size_t(p0 + n) * s.out_c + oc0;
      if constexpr (kAdd)
        epilogue.template store_add<kLeftShifts>(acc[n], *add, skip + at, out + at);
      else
        epilogue.template store<kLeftShifts>(acc[n], out + at);
    }
  }
}

// Every block over the pixels [p_begin, p_end).
template <class K, bool kLeftShifts, bool kAdd>
void run_blocks(const PackedConv& c, const typename K::AddLanes* add, const std::uint8_t* in, const std::uint8_t* skip,
                std::uint8_t* out, const std::uint8_t* cols, int p_begin, int p_end) {
  static_assert(K::kBlockVecs >= 1 && K::kBlockVecs <= 4);
  constexpr int kBlock = K::kLanes * K::kBlockVecs;
  const int out_c = c.shape().out_c;
  // A full block's weights: k_padded / kGroupK groups x kBlockVecs vectors.
  const std::size_t block_bytes = std::size_t(c.k_padded / K::kGroupK) * K::kBlockVecs * K::kGroupVecBytes;
  for (int oc0 = 0; oc0 < out_c; oc0 += kBlock) {
    const std::int8_t* w = c.weights.data() + std::size_t(oc0 / kBlock) * block_bytes;
    // The last block may have fewer vectors; each count is its own tile shape.
    switch (block_vecs(out_c, oc0, K::kBlockVecs, K::kLanes)) {
      case 1: conv_block<K, 1, kLeftShifts, kAdd>(c, add, in, skip, out, cols, oc0, w, p_begin, p_end); break;
      case 2:
        if constexpr (K::kBlockVecs >= 2)
          conv_block<K, 2, kLeftShifts, kAdd>(c, add, in, skip, out, cols, oc0, w, p_begin, p_end);
        break;
      case 3:
        if constexpr (K::kBlockVecs >= 3)
          conv_block<K, 3, kLeftShifts, kAdd>(c, add, in, skip, out, cols, oc0, w, p_begin, p_end);
        break;
      default:
        if constexpr (K::kBlockVecs >= 4)
          conv_block<K, 4, kLeftShifts, kAdd>(c, add, in, skip, out, cols, oc0, w, p_begin, p_end);
        break;
    }
  }
}

// Direct: blocks outer, pixels inner, so a block's weights stay in cache.
// im2col: pixels outer (kGatherPixels at a time, gathered once), blocks inner
// (the stems' weights are small).
template <class K, bool kLeftShifts, bool kAdd>
void run(const PackedConv& c, const typename K::AddLanes* add, const std::uint8_t* in, const std::uint8_t* skip,
         std::uint8_t* out, std::byte* scratch) {
  const ConvShape& s = c.shape();
  const int pixels = s.out_h() * s.out_w();
  auto* const buffer = reinterpret_cast<std::uint8_t*>(scratch);
  if (!c.im2col) {
    // Padded taps never read the input (their corrections are added), so
    // scratch holds only the row-tap gather slots.
    run_blocks<K, kLeftShifts, kAdd>(c, add, in, skip, out, buffer, 0, pixels);
    return;
  }
  const std::uint8_t zp = std::uint8_t(c.input_zero_point);
  for (int p0 = 0; p0 < pixels; p0 += K::kGatherPixels) {
    const int p1 = std::min(pixels, p0 + K::kGatherPixels);
    for (int p = p0; p < p1; ++p) {
      gather_patch(s, in, p / s.out_w(), p % s.out_w(), zp, c.k_padded, buffer + std::size_t(p - p0) * c.k_padded);
    }
    run_blocks<K, kLeftShifts, kAdd>(c, add, in, skip, out, buffer, p0, p1);
  }
}

template <class K>
constexpr bool gathers_whole_tiles() {
  for (int m = 1; m <= K::kBlockVecs; ++m)
    if (K::kGatherPixels % K::tile_pixels(m) != 0) return false;
  return true;
}

// The ConvKernel of a microkernel K.
template <class K>
void conv_u8(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  static_assert(gathers_whole_tiles<K>(), "im2col gathers whole tiles of every block width");
  if (c.left_shifts)
    run<K, true, false>(c, nullptr, in, nullptr, out, scratch);
  else
    run<K, false, false>(c, nullptr, in, nullptr, out, scratch);
}

// The ConvAddKernel of a microkernel K: the add's constants made once per
// call, its arithmetic in K::AddEpilogue.
template <class K>
void conv_add_u8(const PackedConv& c, const AddParams& add, const std::uint8_t* in, const std::uint8_t* skip,
                 std::uint8_t* out, std::byte* scratch) {
  static_assert(gathers_whole_tiles<K>(), "im2col gathers whole tiles of every block width");
  const typename K::AddLanes lanes = K::make_add_lanes(add);
  if (c.left_shifts)
    run<K, true, true>(c, &lanes, in, skip, out, scratch);
  else
    run<K, false, true>(c, &lanes, in, skip, out, scratch);
}

// What every packer does once the weights are in K's layout: the bias with
// its padding corrections, the requantisation lanes, and K's kernels.
template <class K>
void finish_pack(PackedConv& c, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias) {
  pack_bias<K>(c, weights_ohwi, bias);
  K::pack_requant_lanes(c);
  c.kernel = &conv_u8<K>;
  c.kernel_add = &conv_add_u8<K>;
}

}  // namespace conv
}  // namespace
}  // namespace sparseface
