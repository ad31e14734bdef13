// The tiling driver of the ymm convolution kernels (avx2_vnni/, avx2_madd/):
// output channels in blocks of Dot::kBlockVecs ymm of 8 (the last block has
// only the ymm it needs), tiles of N pixels x M ymm held in N*M
// accumulators, in place for in_c % 4 == 0, and for the stems either whole
// kernel rows in place (row taps, gathered at the borders) or im2col
// (conv_ymm_pack.h's set_layout); padded taps are skipped (their zp_in * w
// added from tap_corrections), the zero point folded into the bias, AVX2
// requantisation. Only the dot product of one group of kGroupK k differs
// between the paths, so that is the template parameter `Dot`:
//
//   struct Dot {
//     static constexpr int kBlockVecs;         // ymm per output-channel block (2, 3 or 4)
//     static constexpr int kGroupK;            // k per group: 4, or 8 (tap_bytes a multiple of it)
//     static constexpr int kGroupVecBytes;     // packed weight bytes per group and ymm
//     static constexpr int kGatherPixels;      // im2col rows gathered at once (a multiple of every tile)
//     static constexpr int tile_pixels(int m); // N for M ymm of channels (16 ymm in all)
//     template <int N, int M>                  // a[n][m] += x[n][k..k+kGroupK-1] . w[m] (one
//     static void group(__m256i (&a)[N][M],    // group; w: that group's packed weights, M *
//                       const std::uint8_t* const (&x)[N], const std::int8_t* w, int k);
//   };                                         // kGroupVecBytes bytes)
//
// Internal linkage (as conv_gather.h): each kernel file compiles its own copy
// with its own -m flags.
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/conv.h"
#include "nn/kernels/conv_gather.h"
#include "nn/kernels/conv_ymm_pack.h"

namespace sparseface {
namespace {
namespace ymm {

inline std::uint32_t load_u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// Runs body(a) on a local copy `a` of the tile: on acc itself (the
// caller's array) GCC 12 stores every accumulator back to the stack each
// group (a review found that in the first avx2_vnni kernel). The body runs
// every tap and group of the tile, so the accumulators stay in registers
// from the bias to the requantisation.
template <int N, int M, class Body>
inline void with_local_tile(__m256i (&acc)[N][M], Body&& body) {
  __m256i a[N][M];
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
template <class Dot, int M, bool kLeftShifts>
void conv_block(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, const std::uint8_t* cols, int oc0, const std::int8_t* w_block, int p_begin, int p_end) {
  constexpr int N = Dot::tile_pixels(M);
  const ConvShape& s = c.shape();
  const int out_w = s.out_w();
  static_assert(N <= kMaxTilePixels, "a row-tap gather slot per tile pixel");
  const int groups_per_tap = c.tap_bytes / Dot::kGroupK;
  const std::size_t tap_stride = std::size_t(groups_per_tap) * M * Dot::kGroupVecBytes;
  // The last tap's offset from a pixel's top-left input position.
  const int kh_reach = (s.kernel_h - 1) * s.dilation_h, kw_reach = (s.kernel_w - 1) * s.dilation_w;
  const int taps_w = c.row_taps ? 1 : s.kernel_w;  // taps per kernel row
  const std::size_t input_size = s.input_size();
  // Row taps: the kernel row at input row ih (inside) for the pixel whose
  // window starts at column iw0: in place when all of it and its read of
  // tap_bytes lie inside, else gathered into slot n of `cols` (scratch).
  // Fixed-size moves only (conv_gather.h): a library call here would make
  // the compiler keep the tile's accumulators in memory.
  const int row_bytes = s.kernel_w * s.in_c;
  auto row_tap = [&](int ih, int iw0, int n) -> const std::uint8_t* {
    const std::size_t start = std::size_t(ih) * s.in_w * s.in_c;
    if (iw0 >= 0 && iw0 + s.kernel_w <= s.in_w &&
        start + std::size_t(iw0) * s.in_c + std::size_t(c.tap_bytes) <= input_size) {
      return in + start + std::size_t(iw0) * s.in_c;
    }
    std::uint8_t* slot = const_cast<std::uint8_t*>(cols) + std::size_t(n) * c.tap_bytes;
    const std::uint8_t zp = std::uint8_t(c.input_zero_point);
    for (int kw = 0; kw < s.kernel_w; ++kw) {
      const int iw = iw0 + kw;
      if (iw >= 0 && iw < s.in_w) copy_run(slot + kw * s.in_c, in + start + std::size_t(iw) * s.in_c, std::size_t(s.in_c));
      else fill_run(slot + kw * s.in_c, zp, std::size_t(s.in_c));
    }
    fill_run(slot + row_bytes, zp, std::size_t(c.tap_bytes - row_bytes));
    return slot;
  };

  auto load = [](const std::int32_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); };
  __m256i bias[M];
  avx2::RequantLanes lanes[M];
  const std::int32_t* rq = c.requant_lanes.data();
  for (int m = 0; m < M; ++m) {
    const int oc = oc0 + m * kLanes;
    bias[m] = load(c.bias.data() + oc);
    lanes[m] = avx2::make_lanes(load(rq + oc), load(rq + c.oc_padded + oc), load(rq + 2 * c.oc_padded + oc));
  }
  const avx2::RequantOutput qout =
      avx2::make_output(c.requant.output_zero_point, c.requant.output_min, c.requant.output_max);
  // Only the last block of a layer whose out_c is not a multiple of 8 * M
  // stores fewer bytes than its vectors hold.
  constexpr int kFullBytes = M * kLanes;
  const int out_bytes = std::min(s.out_c - oc0, kFullBytes);

  // The tile's first output pixel as (row, column), stepped from tile to
  // tile: two integer divisions per tile were 3% of a 64-channel 3x3 layer.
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
    __m256i acc[N][M];
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) acc[n][m] = bias[m];

    constexpr std::size_t kGroupBytes = std::size_t(M) * Dot::kGroupVecBytes;
    with_local_tile(acc, [&](__m256i (&a)[N][M]) {
      if (c.im2col) {
        const std::uint8_t* x[N];
        for (int n = 0; n < N; ++n) {
          x[n] = cols + std::size_t(p0 + std::min(n, count - 1) - p_begin) * c.k_padded;
        }
        for (int g = 0; g < groups_per_tap; ++g) Dot::template group<N, M>(a, x, w_block + g * kGroupBytes, Dot::kGroupK * g);
        return;
      }
      // Every tap of every pixel inside the input, and (row taps) every row's
      // read of tap_bytes within the tensor (most tiles of a large map): the
      // taps' pointers are the pixels' top-left plus one offset per tap,
      // with no bounds tests.
      bool interior = true;
      for (int n = 0; n < N; ++n) {
        interior = interior && ih0[n] >= 0 && iw0[n] >= 0 && ih0[n] + kh_reach < s.in_h &&
                   iw0[n] + kw_reach < s.in_w;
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
            for (int g = 0; g < groups_per_tap; ++g) Dot::template group<N, M>(a, x, w + g * kGroupBytes, Dot::kGroupK * g);
          }
        }
        return;
      }
      // A tap that lies in the padding for a pixel adds zp_in * w there,
      // which is that tap's correction (pack_bias_requant): added instead of
      // running its groups. On a 2 x 2 map 5 of a 3 x 3 kernel's 9 taps are
      // padding for every pixel; on 8 x 8, 16% of all. A row tap is in the
      // padding when its row is; one that crosses the left or right border
      // is gathered into the pixel's slot in scratch (zp_in outside).
      const std::int8_t* w = w_block;
      const std::int32_t* correction = c.tap_corrections.data() + oc0;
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
          if (inside_count == N) {
            for (int g = 0; g < groups_per_tap; ++g) Dot::template group<N, M>(a, x, w + g * kGroupBytes, Dot::kGroupK * g);
            continue;
          }
#pragma GCC unroll 12
          for (int n = 0; n < N; ++n) {
            if (inside[n]) {
              // One pixel alone (the others of the tile are in the padding).
              const std::uint8_t* const x1[1] = {x[n]};
              __m256i one[1][M];
#pragma GCC unroll 4
              for (int m = 0; m < M; ++m) one[0][m] = a[n][m];
              for (int g = 0; g < groups_per_tap; ++g) Dot::template group<1, M>(one, x1, w + g * kGroupBytes, Dot::kGroupK * g);
#pragma GCC unroll 4
              for (int m = 0; m < M; ++m) a[n][m] = one[0][m];
            } else {
#pragma GCC unroll 4
              for (int m = 0; m < M; ++m) a[n][m] = _mm256_add_epi32(a[n][m], load(correction + m * kLanes));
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
      std::uint8_t* o = out + std::size_t(p0 + n) * s.out_c + oc0;
      const __m256i bytes = avx2::requantize_bytes<M, kLeftShifts>(acc[n], lanes, qout);
      if (out_bytes == kFullBytes) std::memcpy(o, &bytes, kFullBytes);
      else std::memcpy(o, &bytes, std::size_t(out_bytes));
    }
  }
}

// Every block over the pixels [p_begin, p_end).
template <class Dot, bool kLeftShifts>
void run_blocks(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, const std::uint8_t* cols, int p_begin, int p_end) {
  static_assert(Dot::kBlockVecs >= 2 && Dot::kBlockVecs <= 4);
  constexpr int kBlock = kLanes * Dot::kBlockVecs;
  const int out_c = c.shape().out_c;
  // A full block's weights: k_padded / kGroupK groups x kBlockVecs ymm.
  const std::size_t block_bytes = std::size_t(c.k_padded / Dot::kGroupK) * Dot::kBlockVecs * Dot::kGroupVecBytes;
  for (int oc0 = 0; oc0 < out_c; oc0 += kBlock) {
    const std::int8_t* w = c.weights.data() + std::size_t(oc0 / kBlock) * block_bytes;
    // The last block may have fewer ymm; each count is its own tile shape.
    switch (block_vecs(out_c, oc0, Dot::kBlockVecs)) {
      case 1: conv_block<Dot, 1, kLeftShifts>(c, in, out, cols, oc0, w, p_begin, p_end); break;
      case 2: conv_block<Dot, 2, kLeftShifts>(c, in, out, cols, oc0, w, p_begin, p_end); break;
      case 3:
        if constexpr (Dot::kBlockVecs >= 3) {
          conv_block<Dot, 3, kLeftShifts>(c, in, out, cols, oc0, w, p_begin, p_end);
        }
        break;
      default:
        if constexpr (Dot::kBlockVecs >= 4) {
          conv_block<Dot, 4, kLeftShifts>(c, in, out, cols, oc0, w, p_begin, p_end);
        }
        break;
    }
  }
}

// Direct: blocks outer, pixels inner, so a block's weights stay in cache.
// im2col: pixels outer (kGatherPixels at a time, gathered once), blocks inner
// (the stems' weights are small).
template <class Dot, bool kLeftShifts>
void run(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  const ConvShape& s = c.shape();
  const int pixels = s.out_h() * s.out_w();
  auto* const buffer = reinterpret_cast<std::uint8_t*>(scratch);
  if (!c.im2col) {
    // Padded taps never read the input (their corrections are added), so
    // scratch holds only the row-tap gather slots.
    run_blocks<Dot, kLeftShifts>(c, in, out, buffer, 0, pixels);
    return;
  }
  const std::uint8_t zp = std::uint8_t(c.input_zero_point);
  for (int p0 = 0; p0 < pixels; p0 += Dot::kGatherPixels) {
    const int p1 = std::min(pixels, p0 + Dot::kGatherPixels);
    for (int p = p0; p < p1; ++p) {
      gather_patch(s, in, p / s.out_w(), p % s.out_w(), zp, c.k_padded,
                   buffer + std::size_t(p - p0) * c.k_padded);
    }
    run_blocks<Dot, kLeftShifts>(c, in, out, buffer, p0, p1);
  }
}

// The ConvKernel of a ymm path.
template <class Dot>
void conv_u8(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  static_assert([] {
    for (int m = 1; m <= Dot::kBlockVecs; ++m)
      if (Dot::kGatherPixels % Dot::tile_pixels(m) != 0) return false;
    return true;
  }(), "im2col gathers whole tiles of every block width");
  if (c.left_shifts) run<Dot, true>(c, in, out, scratch);
  else run<Dot, false>(c, in, out, scratch);
}

}  // namespace ymm
}  // namespace
}  // namespace sparseface
