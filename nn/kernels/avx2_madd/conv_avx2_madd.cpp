// int8 convolution with AVX2 alone, for the x86 CPUs without AVX-VNNI or
// AVX-512 (Zen 2/3, Intel before Ice Lake / Alder Lake). The same scheme as
// avx2_vnni/conv_avx2_vnni.cpp (tiles of N pixels x M ymm of 8 output
// channels, in place for in_c % 4 == 0, im2col otherwise, the same bias and
// zero-point folding and requantisation), with vpdpbusd emulated exactly by
// vpmaddwd on 16-bit lanes.
//
// One group of four k: vpdpbusd adds x0*w0 + x1*w1 + x2*w2 + x3*w3 (u8 x s8)
// to each int32 lane. Here the pixel's four bytes x are broadcast to every
// 32-bit lane and split into two vectors of s16 pairs,
//   x_even = x & 0x00ff00ff   -> (x0, x2) zero-extended
//   x_odd  = x >> 8 per s16   -> (x1, x3)
// and the weights are packed at load as s16 pairs (w0, w2) and (w1, w3), so
//   acc += madd(x_even, w_even) + madd(x_odd, w_odd)
// is that same sum. Each s16 x s16 product of a u8 and an s8 lies within
// +-255 * 127, and vpmaddwd's pair sum within +-2 * 32385: neither saturates
// (vpmaddwd saturates only for -32768 * -32768 twice), so the accumulator is
// exactly the reference's. vpmaddubsw, one instruction fewer, is NOT exact:
// its s16 pair sums saturate (255 * 127 * 2 > 32767).
//
// Packed weights: output channels in blocks of 16 (two ymm of 8 channels;
// the last block has only the ymm it needs), and within a block the reduction
// index k = (kh * kernel_w + kw) * in_c + ic in groups of four, each group
// and ymm two ymm of 8 channels x 2 s16: [k/4][ymm][even, odd][8 channels]
// [2 x s16], twice the bytes of the VNNI layout. Missing channels and k
// beyond the kernel are zero weights.
//
// Exactness of the folding: as in the VNNI kernel, the accumulator is
// bias - zp_in * sum(w) + sum(q * w) = bias + sum((q - zp_in) * w) (padded
// taps add zp_in * w - zp_in * w = 0); pack_conv bounds every partial sum
// within int32.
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
constexpr int kVecBytes = 32;
constexpr int kGroupVecBytes = 2 * kVecBytes;  // per group of four k and ymm: the even and the odd pairs

// Pixels per tile for M ymm of channels. Each group of four k takes, per
// pixel, a broadcast and its two halves (3 ymm at most live) and, per ymm of
// channels, two weight vectors: M = 2: 8 accumulators + 4 weights + the
// temporaries; M = 1: 10 + 2 + the temporaries (16 ymm in all).
// ResNet's maps have 4^n pixels, so 4 leaves no partial tiles there.
constexpr int tile_pixels(int m) { return m == 2 ? 4 : 10; }

constexpr int kGatherPixels = 40;  // im2col rows gathered at once: a multiple of every tile
static_assert(kGatherPixels % tile_pixels(1) == 0 && kGatherPixels % tile_pixels(2) == 0);

inline std::uint32_t load_u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// acc[n][m] += sum over `groups` groups of four k of x[n][k] * w[k][m].
// The loop runs on a local copy of the tile: on acc itself (the caller's
// array) GCC 12 stores every accumulator back to the stack each group.
template <int N, int M>
inline void dot_groups(__m256i (&acc)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w,
                       int groups) {
  const __m256i even_bytes = _mm256_set1_epi32(0x00ff00ff);
  __m256i a[N][M];
#pragma GCC unroll 12
  for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) a[n][m] = acc[n][m];
  for (int g = 0; g < groups; ++g) {
    __m256i w_even[M], w_odd[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) {
      const std::int8_t* p = w + (g * M + m) * kGroupVecBytes;
      w_even[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
      w_odd[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(p + kVecBytes));
    }
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m256i xb = _mm256_set1_epi32(int(load_u32(x[n] + 4 * g)));
      const __m256i x_even = _mm256_and_si256(xb, even_bytes);
      const __m256i x_odd = _mm256_srli_epi16(xb, 8);
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const __m256i dot = _mm256_add_epi32(_mm256_madd_epi16(x_even, w_even[m]),
                                             _mm256_madd_epi16(x_odd, w_odd[m]));
        a[n][m] = _mm256_add_epi32(a[n][m], dot);
      }
    }
  }
#pragma GCC unroll 12
  for (int n = 0; n < N; ++n)
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) acc[n][m] = a[n][m];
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
  const std::size_t tap_stride = std::size_t(groups_per_tap) * M * kGroupVecBytes;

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
    // Two bytes per weight: a full block is k_padded * 16 channels * 2.
    const std::int8_t* w = c.weights.data() + std::size_t(oc0 / kBlock) * c.k_padded * kBlock * 2;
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

void conv_u8_avx2_madd(const PackedConv& c, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  if (c.left_shifts) run<true>(c, in, out, scratch);
  else run<false>(c, in, out, scratch);
}

}  // namespace

void pack_conv_avx2_madd(PackedConv& c, std::span<const std::int8_t> weights_ohwi,
                         std::span<const std::int32_t> bias) {
  const ConvShape& s = c.shape();
  const int k = s.kernel_h * s.kernel_w * s.in_c;
  c.im2col = s.in_c % 4 != 0;
  c.k_padded = (k + 3) / 4 * 4;
  c.taps = c.im2col ? 1 : s.kernel_h * s.kernel_w;
  c.oc_padded = (s.out_c + kLanes - 1) / kLanes * kLanes;
  c.scratch_bytes_ = c.im2col ? std::size_t(kGatherPixels) * c.k_padded : std::size_t(s.in_c);

  // Blocks of 16 channels; the last holds only the ymm it needs. Two bytes
  // per weight.
  std::size_t total = 0;
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    const int vecs = std::min(kBlockVecs, (s.out_c - oc0 + kLanes - 1) / kLanes);
    total += std::size_t(c.k_padded) * vecs * kLanes * 2;
  }
  c.weights = AlignedBuffer<std::int8_t>(total);
  std::int8_t* dst = c.weights.data();
  auto weight = [&](int oc, int kk) -> std::int16_t {
    return (oc < s.out_c && kk < k) ? weights_ohwi[std::size_t(oc) * k + kk] : std::int16_t{0};
  };
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    const int vecs = std::min(kBlockVecs, (s.out_c - oc0 + kLanes - 1) / kLanes);
    for (int g = 0; g < c.k_padded / 4; ++g)
      for (int m = 0; m < vecs; ++m)
        for (int half = 0; half < 2; ++half)  // even: k 0 and 2 of the group; odd: 1 and 3
          for (int lane = 0; lane < kLanes; ++lane) {
            const int oc = oc0 + m * kLanes + lane;
            const std::int16_t pair[2] = {weight(oc, g * 4 + half), weight(oc, g * 4 + half + 2)};
            std::memcpy(dst, pair, sizeof pair);
            dst += sizeof pair;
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
  c.kernel = &conv_u8_avx2_madd;
}

}  // namespace sparseface
