// int8 convolution with AVX2 + AVX-VNNI (VEX vpdpbusd on ymm: 32 u8 x s8
// products summed in fours into 8 int32 lanes per instruction). The same
// scheme as avx512_vnni/conv_avx512_vnni.cpp at half the width and with 16
// registers instead of 32.
//
// Packed weights: output channels in blocks of 16 (two ymm of 8 channels;
// the last block has only the ymm it needs), and within a block the reduction
// index k = (kh * kernel_w + kw) * in_c + ic in groups of four, each group a
// ymm of 8 channels x 4 bytes: [k/4][ymm][8 channels][4 bytes]. Missing
// channels and k beyond the kernel are zero weights.
//
// The kernel computes a tile of N output pixels x M ymm of channels in N*M
// accumulators: per group of four input channels it loads M weight vectors
// and broadcasts each pixel's four input bytes. Input channels are read in
// place when in_c is a multiple of 4 (padded taps read a row of zp_in bytes
// in scratch); otherwise (the stems, 1 or 6 channels) each tile's patches are
// gathered into scratch first (im2col), with k padded to a multiple of 4.
//
// Exactness: vpdpbusd sums u8 * s8 without saturation, so the accumulator is
// bias - zp_in * sum(w) + sum(q * w), which equals the reference's
// bias + sum((q - zp_in) * w) (padded taps add zp_in * w - zp_in * w = 0);
// pack_conv bounds every partial sum within int32.
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/conv_gather.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {

constexpr int kLanes = 8;       // int32 lanes per ymm = output channels per ymm
constexpr int kBlockVecs = 2;   // ymm per output-channel block
constexpr int kBlock = kLanes * kBlockVecs;
constexpr int kGatherPixels = 24;  // im2col rows gathered at once: a multiple of every tile
constexpr int kVecBytes = 32;

// Pixels per tile for M ymm of channels: 12 accumulators, leaving registers
// for M weights and a broadcast (16 ymm in all).
constexpr int tile_pixels(int m) { return m == 2 ? 6 : 12; }

inline std::uint32_t load_u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// acc[n][m] += sum over `groups` groups of four k of x[n][k] * w[k][m].
template <int N, int M>
inline void dot_groups(__m256i (&acc)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w,
                       int groups) {
  for (int g = 0; g < groups; ++g) {
    __m256i wv[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) {
      wv[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(w + (g * M + m) * kVecBytes));
    }
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m256i xb = _mm256_set1_epi32(int(load_u32(x[n] + 4 * g)));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) acc[n][m] = _mm256_dpbusd_avx_epi32(acc[n][m], xb, wv[m]);
    }
  }
}

// One block of M vectors of output channels starting at oc0, over the pixels
// [p_begin, p_end). In im2col mode `cols` holds those pixels' patches.
template <int M, bool kLeftShifts>
void conv_block(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, const std::uint8_t* zp_row,
                const std::uint8_t* cols, int oc0, const std::int8_t* w_block, int p_begin, int p_end) {
  constexpr int N = tile_pixels(M);
  const ConvShape& s = c.shape();
  const int out_w = s.out_w();
  const int groups_per_tap = c.im2col ? c.k_padded / 4 : s.in_c / 4;
  const std::size_t tap_stride = std::size_t(groups_per_tap) * M * kVecBytes;

  auto load = [](const std::int32_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); };
  __m256i bias[M];
  avx2::RequantLanes lanes[M];
  const std::int32_t* rq = c.requant_lanes.data();
  for (int m = 0; m < M; ++m) {
    const int oc = oc0 + m * kLanes;
    bias[m] = load(c.bias.data() + oc);
    lanes[m].multiplier = load(rq + oc);
    lanes[m].right = load(rq + c.oc_padded + oc);
    lanes[m].left = load(rq + 2 * c.oc_padded + oc);
  }
  const avx2::RequantOutput qout{_mm256_set1_epi32(c.requant.output_zero_point),
                                 _mm256_set1_epi32(c.requant.output_min),
                                 _mm256_set1_epi32(c.requant.output_max)};
  int store_bytes[M];
  for (int m = 0; m < M; ++m) store_bytes[m] = std::clamp(s.out_c - (oc0 + m * kLanes), 0, kLanes);

  for (int p0 = p_begin; p0 < p_end; p0 += N) {
    const int count = std::min(N, p_end - p0);
    int ih0[N], iw0[N];  // the tile's top-left input positions
    for (int n = 0; n < N; ++n) {
      const int p = p0 + std::min(n, count - 1);  // the tail repeats the last pixel, unstored
      ih0[n] = (p / out_w) * s.stride_h - s.pad_top;
      iw0[n] = (p % out_w) * s.stride_w - s.pad_left;
    }
    __m256i acc[N][M];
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
        const std::uint64_t bytes = avx2::to_bytes(avx2::requantize<kLeftShifts>(acc[n][m], lanes[m], qout));
        std::memcpy(o + m * kLanes, &bytes, std::size_t(store_bytes[m]));
      }
    }
  }
}

// Every block over the pixels [p_begin, p_end).
template <bool kLeftShifts>
void run_blocks(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, const std::uint8_t* zp_row,
                const std::uint8_t* cols, int p_begin, int p_end) {
  const int out_c = c.shape().out_c;
  for (int oc0 = 0; oc0 < out_c; oc0 += kBlock) {
    const int vecs = std::min(kBlockVecs, (out_c - oc0 + kLanes - 1) / kLanes);
    const std::int8_t* w = c.weights.data() + std::size_t(oc0 / kBlock) * c.k_padded * kBlock;
    if (vecs == 1) conv_block<1, kLeftShifts>(c, in, out, zp_row, cols, oc0, w, p_begin, p_end);
    else conv_block<2, kLeftShifts>(c, in, out, zp_row, cols, oc0, w, p_begin, p_end);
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
    std::memset(buffer, c.input_zero_point, std::size_t(s.in_c));
    run_blocks<kLeftShifts>(c, in, out, buffer, nullptr, 0, pixels);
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

void conv_u8_avx2_vnni(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  if (c.left_shifts) run<true>(c, in, out, scratch);
  else run<false>(c, in, out, scratch);
}

}  // namespace

void pack_conv_avx2_vnni(PackedConv& c, std::span<const std::int8_t> weights_ohwi,
                           std::span<const std::int32_t> bias) {
  const ConvShape& s = c.shape();
  const int k = s.kernel_h * s.kernel_w * s.in_c;
  c.im2col = s.in_c % 4 != 0;
  c.k_padded = (k + 3) / 4 * 4;
  c.taps = c.im2col ? 1 : s.kernel_h * s.kernel_w;
  c.oc_padded = (s.out_c + kLanes - 1) / kLanes * kLanes;
  c.scratch_bytes_ = c.im2col ? std::size_t(kGatherPixels) * c.k_padded : std::size_t(s.in_c);

  // Blocks of 16 channels; the last holds only the ymm it needs.
  std::size_t total = 0;
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    const int vecs = std::min(kBlockVecs, (s.out_c - oc0 + kLanes - 1) / kLanes);
    total += std::size_t(c.k_padded) * vecs * kLanes;
  }
  c.weights = AlignedBuffer<std::int8_t>(total);
  std::int8_t* dst = c.weights.data();
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    const int vecs = std::min(kBlockVecs, (s.out_c - oc0 + kLanes - 1) / kLanes);
    for (int g = 0; g < c.k_padded / 4; ++g)
      for (int m = 0; m < vecs; ++m)
        for (int lane = 0; lane < kLanes; ++lane)
          for (int j = 0; j < 4; ++j) {
            const int oc = oc0 + m * kLanes + lane, kk = g * 4 + j;
            *dst++ = (oc < s.out_c && kk < k) ? weights_ohwi[std::size_t(oc) * k + kk] : std::int8_t{0};
          }
  }

  c.bias = AlignedBuffer<std::int32_t>(std::size_t(c.oc_padded));
  c.requant_lanes = AlignedBuffer<std::int32_t>(3 * std::size_t(c.oc_padded));
  c.left_shifts = false;
  for (int oc = 0; oc < s.out_c; ++oc) {
    c.bias[std::size_t(oc)] =
        bias[std::size_t(oc)] - c.input_zero_point * weight_sum(weights_ohwi, std::size_t(k), oc);
    const QuantizedMultiplier q = c.requant.channels[std::size_t(oc)];
    c.requant_lanes[std::size_t(oc)] = q.multiplier;
    c.requant_lanes[std::size_t(c.oc_padded + oc)] = q.shift < 0 ? -q.shift : 0;
    c.requant_lanes[std::size_t(2 * c.oc_padded + oc)] = q.shift > 0 ? q.shift : 0;
    c.left_shifts = c.left_shifts || q.shift > 0;
  }
  c.kernel = &conv_u8_avx2_vnni;
}

}  // namespace sparseface
