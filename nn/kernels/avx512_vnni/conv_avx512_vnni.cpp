// int8 convolution with AVX-512 VNNI (vpdpbusd: 64 u8 x s8 products summed in
// fours into 16 int32 lanes per instruction).
//
// Packed weights: output channels in blocks of 64 (four zmm of 16 channels;
// the last block has only the zmm it needs), and within a block the reduction
// index k = (kh * kernel_w + kw) * in_c + ic in groups of four, each group a
// zmm of 16 channels x 4 bytes: [k/4][zmm][16 channels][4 bytes]. Missing
// channels and k beyond the kernel are zero weights.
//
// The kernel computes a tile of N output pixels x M zmm of channels in N*M
// accumulators: per group of four input channels it loads M weight vectors
// and broadcasts each pixel's four input bytes. Input channels are read in
// place when in_c is a multiple of 4 (padded taps read a row of zp_in bytes
// in scratch). Otherwise (the stems, 1 or 6 channels) a tap is a whole kernel
// row, kernel_w * in_c contiguous input bytes padded to a multiple of 4 (the
// padding reads the next pixel's bytes against zero weights), read in place
// where the row lies inside the input and gathered into scratch at the
// borders; with dilation as well, each tile's patches are gathered whole
// (im2col).
//
// Exactness: vpdpbusd sums u8 * s8 without saturation, so the accumulator is
// bias - zp_in * sum(w) + sum(q * w), which equals the reference's
// bias + sum((q - zp_in) * w) (padded taps add zp_in * w - zp_in * w = 0);
// pack_conv bounds every partial sum within int32.
#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "nn/kernels/avx512_vnni/requant_avx512.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {

constexpr int kLanes = 16;      // int32 lanes per zmm = output channels per zmm
constexpr int kMaxBlockVecs = 4;  // zmm per output-channel block, at most
constexpr int kGatherPixels = 24;  // im2col rows gathered at once: a multiple of every tile
constexpr int kMaxTile = 12;       // pixels per tile, at most


// Pixels per tile for M zmm of channels: about 24 accumulators, leaving
// registers for M weights and a broadcast.
constexpr int tile_pixels(int m) { return m == 4 ? 6 : m == 3 ? 8 : 12; }

inline std::uint32_t load_u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// acc[n][m] += sum over `groups` groups of four k of x[n][k] * w[k][m].
template <int N, int M>
inline void dot_groups(__m512i (&acc)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w,
                       int groups) {
  for (int g = 0; g < groups; ++g) {
    __m512i wv[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) wv[m] = _mm512_load_si512(w + (g * M + m) * 64);
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m512i xb = _mm512_set1_epi32(int(load_u32(x[n] + 4 * g)));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) acc[n][m] = _mm512_dpbusd_epi32(acc[n][m], xb, wv[m]);
    }
  }
}

// Copies n <= 64 bytes with one masked load and store (no libc call: the
// stems copy 7 to 42 bytes per kernel row, 7 rows per pixel).
inline void copy_small(std::uint8_t* dst, const std::uint8_t* src, std::size_t n) {
  const __mmask64 mask = n >= 64 ? ~__mmask64{0} : (__mmask64{1} << n) - 1;
  _mm512_mask_storeu_epi8(dst, mask, _mm512_maskz_loadu_epi8(mask, src));
}

// Sets n <= 64 bytes to v, likewise without a call.
inline void fill_small(std::uint8_t* dst, std::uint8_t v, std::size_t n) {
  const __mmask64 mask = n >= 64 ? ~__mmask64{0} : (__mmask64{1} << n) - 1;
  _mm512_mask_storeu_epi8(dst, mask, _mm512_set1_epi8(char(v)));
}

// Gathers one output pixel's patch (k order kh, kw, ic) into row, padded
// taps and the k tail as zp_in. A kernel row lying wholly inside the input
// is one copy (dilation 1), which is the common case.
void gather_patch(const ConvShape& s, const std::uint8_t* in, int oh, int ow, std::uint8_t zp,
                  int k_padded, std::uint8_t* row) {
  std::uint8_t* r = row;
  const std::size_t c = std::size_t(s.in_c);
  const int iw0 = ow * s.stride_w - s.pad_left;
  const bool row_inside = s.dilation_w == 1 && iw0 >= 0 && iw0 + s.kernel_w <= s.in_w;
  const std::size_t run = std::size_t(s.kernel_w) * c;
  for (int kh = 0; kh < s.kernel_h; ++kh) {
    const int ih = oh * s.stride_h - s.pad_top + kh * s.dilation_h;
    if (ih < 0 || ih >= s.in_h) {
      std::memset(r, zp, run);
    } else if (row_inside) {
      const std::uint8_t* src = in + (std::size_t(ih) * s.in_w + iw0) * c;
      if (run <= 64) copy_small(r, src, run);
      else std::memcpy(r, src, run);
    } else {
      for (int kw = 0; kw < s.kernel_w; ++kw) {
        const int iw = iw0 + kw * s.dilation_w;
        if (iw >= 0 && iw < s.in_w) std::memcpy(r + kw * c, in + (std::size_t(ih) * s.in_w + iw) * c, c);
        else std::memset(r + kw * c, zp, c);
      }
    }
    r += run;
  }
  std::memset(r, zp, std::size_t(row + k_padded - r));
}

// One block of M vectors of output channels starting at oc0, over the pixels
// [p_begin, p_end). In im2col mode `cols` holds those pixels' patches; in
// row-tap mode it is room for one gathered row per tile pixel.
template <int M, bool kLeftShifts>
void conv_block(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, const std::uint8_t* zp_row,
                const std::uint8_t* cols, int oc0, const std::int8_t* w_block, int p_begin, int p_end) {
  constexpr int N = tile_pixels(M);
  const ConvShape& s = c.shape();
  const int out_w = s.out_w();
  const int groups_per_tap = c.tap_bytes / 4;
  const std::size_t tap_stride = std::size_t(groups_per_tap) * M * 64;
  const std::size_t input_size = s.input_size();

  __m512i bias[M];
  avx512::FusedRequantLanes lanes[M];
  const std::int32_t* rq = c.requant_lanes.data();
  for (int m = 0; m < M; ++m) {
    const int oc = oc0 + m * kLanes;
    bias[m] = _mm512_load_si512(c.bias.data() + oc);
    lanes[m] = avx512::load_fused_lanes(rq + std::size_t(oc / kLanes) * avx512::kFusedVectors * kLanes);
  }
  const avx512::RequantOutput qout{_mm512_set1_epi32(c.requant.output_zero_point),
                                   _mm512_set1_epi32(c.requant.output_min),
                                   _mm512_set1_epi32(c.requant.output_max)};
  __mmask16 store_mask[M];
  for (int m = 0; m < M; ++m) {
    const int valid = std::clamp(s.out_c - (oc0 + m * kLanes), 0, kLanes);
    store_mask[m] = __mmask16((1u << valid) - 1u);
  }

  for (int p0 = p_begin; p0 < p_end; p0 += N) {
    const int count = std::min(N, p_end - p0);
    int ih0[N], iw0[N];  // the tile's top-left input positions
    for (int n = 0; n < N; ++n) {
      const int p = p0 + std::min(n, count - 1);  // the tail repeats the last pixel, unstored
      ih0[n] = (p / out_w) * s.stride_h - s.pad_top;
      iw0[n] = (p % out_w) * s.stride_w - s.pad_left;
    }
    __m512i acc[N][M];
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) acc[n][m] = bias[m];

    if (c.im2col) {
      const std::uint8_t* x[N];
      for (int n = 0; n < N; ++n) {
        x[n] = cols + std::size_t(p0 + std::min(n, count - 1) - p_begin) * c.k_padded;
      }
      dot_groups<N, M>(acc, x, w_block, groups_per_tap);
    } else if (c.row_taps) {
      const std::int8_t* w = w_block;
      const std::size_t row_bytes = std::size_t(s.kernel_w) * s.in_c;
      for (int kh = 0; kh < s.kernel_h; ++kh, w += tap_stride) {
        const std::uint8_t* x[N];
        for (int n = 0; n < N; ++n) {
          const int ih = ih0[n] + kh * s.dilation_h;
          if (unsigned(ih) >= unsigned(s.in_h)) {
            x[n] = zp_row;
            continue;
          }
          // May be "negative" at the left border: only used with in-range bytes.
          const std::size_t offset = (std::size_t(ih) * s.in_w + std::size_t(std::ptrdiff_t(iw0[n]))) * s.in_c;
          if (iw0[n] >= 0 && iw0[n] + s.kernel_w <= s.in_w && offset + c.tap_bytes <= input_size) {
            x[n] = in + offset;
            continue;
          }
          // A border row, gathered. No library calls in this function: a call
          // would make the compiler keep the accumulators in memory.
          std::uint8_t* slot = const_cast<std::uint8_t*>(cols) + std::size_t(n) * c.tap_bytes;
          const int kw_lo = std::max(0, -iw0[n]), kw_hi = std::min(s.kernel_w, s.in_w - iw0[n]);
          if (c.tap_bytes <= 64) {
            // One masked load: the bytes of taps inside the input, zp_in
            // elsewhere (masked-off bytes are never read).
            const unsigned lo = unsigned(kw_lo * s.in_c), hi = unsigned(std::max(kw_hi, kw_lo) * s.in_c);
            const __mmask64 valid = ((hi >= 64 ? ~__mmask64{0} : (__mmask64{1} << hi) - 1)) &
                                    ~((__mmask64{1} << lo) - 1);
            const auto row_start = reinterpret_cast<std::uintptr_t>(in) + offset;
            const __m512i bytes = _mm512_mask_loadu_epi8(_mm512_set1_epi8(char(c.input_zero_point)), valid,
                                                         reinterpret_cast<const void*>(row_start));
            _mm512_mask_storeu_epi8(slot, (c.tap_bytes >= 64 ? ~__mmask64{0} : (__mmask64{1} << c.tap_bytes) - 1),
                                    bytes);
          } else {
            const std::uint8_t zp = std::uint8_t(c.input_zero_point);
            for (int kw = 0; kw < s.kernel_w; ++kw) {
              std::uint8_t* d = slot + std::size_t(kw) * s.in_c;
              const bool inside = kw >= kw_lo && kw < kw_hi;
              const std::uint8_t* src = in + (std::size_t(ih) * s.in_w + (iw0[n] + kw)) * s.in_c;
              for (int ch = 0; ch < s.in_c; ++ch) d[ch] = inside ? src[ch] : zp;
            }
            for (std::size_t b = row_bytes; b < std::size_t(c.tap_bytes); ++b) slot[b] = zp;
          }
          x[n] = slot;
        }
        dot_groups<N, M>(acc, x, w, groups_per_tap);
      }
    } else {
      const std::int8_t* w = w_block;
      for (int kh = 0; kh < s.kernel_h; ++kh) {
        for (int kw = 0; kw < s.kernel_w; ++kw, w += tap_stride) {
          const std::uint8_t* x[N];
          for (int n = 0; n < N; ++n) {
            const int ih = ih0[n] + kh * s.dilation_h, iw = iw0[n] + kw * s.dilation_w;
            const bool inside = unsigned(ih) < unsigned(s.in_h) && unsigned(iw) < unsigned(s.in_w);
            x[n] = inside ? in + (std::size_t(ih) * s.in_w + iw) * s.in_c : zp_row;
          }
          dot_groups<N, M>(acc, x, w, groups_per_tap);
        }
      }
    }

    // Constant trip counts everywhere acc is indexed (here a test, not a
    // shorter loop) let the compiler keep the whole tile in registers.
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      if (n >= count) break;
      std::uint8_t* o = out + std::size_t(p0 + n) * s.out_c + oc0;
      for (int m = 0; m < M; ++m) {
        const __m512i v = avx512::requantize_fused<kLeftShifts>(acc[n][m], lanes[m], qout);
        _mm_mask_storeu_epi8(o + m * kLanes, store_mask[m], _mm512_cvtepi32_epi8(v));
      }
    }
  }
}

// Every block over the pixels [p_begin, p_end).
template <bool kLeftShifts>
void run_blocks(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, const std::uint8_t* zp_row,
                const std::uint8_t* cols, int p_begin, int p_end) {
  const int out_c = c.shape().out_c;
  const int block = c.block_vecs * kLanes;
  for (int oc0 = 0; oc0 < out_c; oc0 += block) {
    const int vecs = std::min(c.block_vecs, (out_c - oc0 + kLanes - 1) / kLanes);
    const std::int8_t* w = c.weights.data() + std::size_t(oc0 / block) * c.k_padded * block;
    switch (vecs) {
      case 1: conv_block<1, kLeftShifts>(c, in, out, zp_row, cols, oc0, w, p_begin, p_end); break;
      case 2: conv_block<2, kLeftShifts>(c, in, out, zp_row, cols, oc0, w, p_begin, p_end); break;
      case 3: conv_block<3, kLeftShifts>(c, in, out, zp_row, cols, oc0, w, p_begin, p_end); break;
      default: conv_block<4, kLeftShifts>(c, in, out, zp_row, cols, oc0, w, p_begin, p_end); break;
    }
  }
}

// Direct: blocks outer, pixels inner, so a block's weights stay in cache.
// im2col: pixels outer (kGatherPixels at a time, gathered once), blocks inner
// (the stems' weights are small).
template <bool kLeftShifts>
void run(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  const ConvShape& s = c.shape();
  const int pixels = s.out_h() * s.out_w();
  auto* const buffer = reinterpret_cast<std::uint8_t*>(scratch);
  if (!c.im2col) {
    // A zp_in row for padded taps; in row-tap mode, gather slots after it.
    std::memset(buffer, c.input_zero_point, std::size_t(c.tap_bytes));
    run_blocks<kLeftShifts>(c, in, out, buffer, buffer + c.tap_bytes, 0, pixels);
    return;
  }
  const std::uint8_t zp = std::uint8_t(c.input_zero_point);
  for (int p0 = 0; p0 < pixels; p0 += kGatherPixels) {
    const int p1 = std::min(pixels, p0 + kGatherPixels);
    for (int p = p0; p < p1; ++p) {
      gather_patch(s, in, p / s.out_w(), p % s.out_w(), zp, c.k_padded,
                   buffer + std::size_t(p - p0) * c.k_padded);
    }
    run_blocks<kLeftShifts>(c, in, out, nullptr, buffer, p0, p1);
  }
}

void conv_u8_avx512_vnni(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  if (c.left_shifts) run<true>(c, in, out, scratch);
  else run<false>(c, in, out, scratch);
}

// Blocks of 64 channels (6-pixel tiles). 32-channel blocks with 12-pixel
// tiles were measured too, interleaved in one session (2026-12-14): equal or
// up to 10% slower on every ResNet-18 3x3 layer at 96 and 256 inputs, so
// every layer uses 64; run_blocks takes either.
int choose_block_vecs(const PackedConv&) { return kMaxBlockVecs; }

}  // namespace

void pack_conv_avx512_vnni(PackedConv& c, std::span<const std::int8_t> weights_ohwi,
                           std::span<const std::int32_t> bias) {
  const ConvShape& s = c.shape();
  const int k = s.kernel_h * s.kernel_w * s.in_c;
  // The reduction as taps of `run` weights each, padded to tap_bytes.
  int run = s.in_c;
  if (s.in_c % 4 == 0) {
    c.taps = s.kernel_h * s.kernel_w;
    c.tap_bytes = s.in_c;
  } else if (s.dilation_w == 1) {
    c.row_taps = true;
    c.taps = s.kernel_h;
    run = s.kernel_w * s.in_c;
    c.tap_bytes = (run + 3) / 4 * 4;
  } else {
    c.im2col = true;
    c.taps = 1;
    run = k;
    c.tap_bytes = (k + 3) / 4 * 4;
  }
  c.k_padded = c.taps * c.tap_bytes;
  c.oc_padded = (s.out_c + kLanes - 1) / kLanes * kLanes;
  c.scratch_bytes_ = c.im2col     ? std::size_t(kGatherPixels) * c.k_padded
                     : c.row_taps ? std::size_t(1 + kMaxTile) * c.tap_bytes
                                  : std::size_t(s.in_c);

  // The last block holds only the zmm it needs.
  c.block_vecs = choose_block_vecs(c);
  const int block = c.block_vecs * kLanes;
  std::size_t total = 0;
  for (int oc0 = 0; oc0 < s.out_c; oc0 += block) {
    const int vecs = std::min(c.block_vecs, (s.out_c - oc0 + kLanes - 1) / kLanes);
    total += std::size_t(c.k_padded) * vecs * kLanes;
  }
  c.weights = AlignedBuffer<std::int8_t>(total);
  std::int8_t* dst = c.weights.data();
  for (int oc0 = 0; oc0 < s.out_c; oc0 += block) {
    const int vecs = std::min(c.block_vecs, (s.out_c - oc0 + kLanes - 1) / kLanes);
    for (int g = 0; g < c.k_padded / 4; ++g)
      for (int m = 0; m < vecs; ++m)
        for (int lane = 0; lane < kLanes; ++lane)
          for (int j = 0; j < 4; ++j) {
            const int oc = oc0 + m * kLanes + lane, kk = g * 4 + j;
            const int tap = kk / c.tap_bytes, r = kk % c.tap_bytes;
            *dst++ = (oc < s.out_c && r < run) ? weights_ohwi[std::size_t(oc) * k + tap * run + r] : std::int8_t{0};
          }
  }

  c.bias = AlignedBuffer<std::int32_t>(std::size_t(c.oc_padded));
  c.requant_lanes = AlignedBuffer<std::int32_t>(std::size_t(avx512::kFusedVectors) * c.oc_padded);
  std::vector<std::int32_t> multipliers(std::size_t(c.oc_padded), 0), shifts(std::size_t(c.oc_padded), 0);
  c.left_shifts = false;
  for (int oc = 0; oc < s.out_c; ++oc) {
    c.bias[std::size_t(oc)] =
        bias[std::size_t(oc)] - c.input_zero_point * weight_sum(weights_ohwi, std::size_t(k), oc);
    const QuantizedMultiplier q = c.requant.channels[std::size_t(oc)];
    multipliers[std::size_t(oc)] = q.multiplier;
    shifts[std::size_t(oc)] = q.shift;
    c.left_shifts = c.left_shifts || q.shift > 0;
  }
  for (int oc = 0; oc < c.oc_padded; oc += kLanes) {
    avx512::fill_fused_lanes(multipliers.data() + oc, shifts.data() + oc,
                             c.requant_lanes.data() + std::size_t(oc / kLanes) * avx512::kFusedVectors * kLanes);
  }
  c.kernel = &conv_u8_avx512_vnni;
}

}  // namespace sparseface
