// int8 convolution with AVX2 alone, for the x86 CPUs without AVX-VNNI or
// AVX-512 (Zen 2/3, Intel before Ice Lake / Alder Lake). The tiling, padding
// and folding are the shared driver's (conv_driver.h), the requantisation
// avx2/'s (conv_tile_avx2.h), as for avx2_vnni/; vpdpbusd is emulated
// exactly by one of three microkernels, chosen per layer at pack time from
// the weights' range and the promised largest input code.
//
// madd (QU8ConvTile4x16c4Avx2Madd, any int8 weights). One group of four k:
// vpdpbusd adds x0*w0 + x1*w1 + x2*w2 + x3*w3 (u8 x s8) to each int32 lane.
// Here the pixel's four bytes x are broadcast to every 32-bit lane and split
// into two vectors of s16 pairs,
//   x_even = x & 0x00ff00ff   -> (x0, x2) zero-extended
//   x_odd  = x >> 8 per s16   -> (x1, x3)
// and the weights are packed as s16 pairs (w0, w2) and (w1, w3), so
//   acc += madd(x_even, w_even) + madd(x_odd, w_odd)
// is that same sum. Each s16 x s16 product of a u8 and an s8 lies within
// +-255 * 127, and vpmaddwd's pair sum within +-2 * 32385: neither saturates
// (vpmaddwd saturates only for -32768 * -32768 twice). Packed weights:
// [k/4][ymm][even, odd][8 channels][2 x s16], twice the bytes of the VNNI
// layout.
//
// ubsw (QU8ConvTile2x32c4Avx2Ubsw; every weight of the layer in [-64, 64],
// e.g. 7-bit quantisation):
//   acc += madd(maddubs(x, w), ones)
// vpmaddubsw sums u8 x s8 in pairs into saturating s16; a pair sum is at
// most 2 * 255 * 64 = 32640 in magnitude, inside [-32768, 32767], so nothing
// saturates and vpmaddwd against ones adds the two pairs into int32 exactly.
// One broadcast per pixel and group and three ops per ymm of channels; in
// its 2-pixel x 4-ymm tile that is 2 + 24 = 26 vector ops per 256 MACs
// against madd's 44 (4 x 2 tile), 16 of them multiplies (vpmaddubsw and
// vpmaddwd), the same count as madd's, which Zen 3 issues on two pipes: the
// ubsw peak loop (peak.h) is that ceiling. The weights keep the VNNI byte
// layout (conv_pack.h), one byte per weight.
// With weights up to 127 a pair reaches 64770 and saturates, hence madd.
//
// ubsw_s16 (QU8ConvTile2x32c8Avx2UbswS16; fits_ubsw_s16: inputs up to 127
// and weights in [-64, 64], i.e. 7-bit activations and weights, and taps of
// whole groups of eight k):
//   acc += madd(maddubs(x[k..k+3], w) + maddubs(x[k+4..k+7], w'), ones)
// Each pair sum is then within 2 * 127 * 64 = 16256 and the s16 vpaddw of
// two within 32512: exact again, and one vpmaddwd and one vpaddd now serve
// 64 MACs. In the 2-pixel x 4-ymm tile per 512 MACs that is 24 multiplies
// (16 vpmaddubsw, 8 vpmaddwd) against ubsw's 32: on Zen 3's two multiply
// pipes a ceiling 4/3 of ubsw's. The weights stay in the VNNI layout: a
// group of eight k is two consecutive groups of four, M ymm apart.
//
// Exactness of the folding: as in the VNNI kernel, the accumulator is
// bias - zp_in * sum(w) + sum(q * w) = bias + sum((q - zp_in) * w) (padded
// taps add zp_in * w - zp_in * w = 0); pack_conv bounds every partial sum
// within int32.
#include <immintrin.h>

#include <cstring>

#include "nn/kernels/avx2/conv_tile_avx2.h"
#include "nn/kernels/conv_driver.h"
#include "nn/kernels/conv_pack.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {

// 4 pixels x 16 channels (2 ymm), groups of 4 k as s16 pairs.
struct QU8ConvTile4x16c4Avx2Madd : avx2::Avx2ConvTile {
  static constexpr int kBlockVecs = 2;
  static constexpr int kGroupK = 4;
  static constexpr int kGroupVecBytes = 2 * kVecBytes;  // the even and the odd s16 pairs
  static constexpr int kGatherPixels = 40;
  // Per group and pixel a broadcast and its two halves (3 ymm at most live),
  // per ymm of channels two weight vectors: M = 2: 8 accumulators + 4
  // weights + the temporaries; M = 1: 10 + 2 + the temporaries (16 ymm in
  // all). ResNet's maps have 4^n pixels, so 4 leaves no partial tiles there.
  static constexpr int tile_pixels(int m) { return m == 2 ? 4 : 10; }

  template <int N, int M>
  static void group(Vec (&a)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w, int k) {
    const __m256i even_bytes = _mm256_set1_epi32(0x00ff00ff);
    __m256i w_even[M], w_odd[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) {
      const std::int8_t* p = w + m * kGroupVecBytes;
      w_even[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
      w_odd[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(p + kVecBytes));
    }
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m256i xb = _mm256_set1_epi32(int(conv::load_u32(x[n] + k)));
      const __m256i x_even = _mm256_and_si256(xb, even_bytes);
      const __m256i x_odd = _mm256_srli_epi16(xb, 8);
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const __m256i dot = _mm256_add_epi32(_mm256_madd_epi16(x_even, w_even[m]), _mm256_madd_epi16(x_odd, w_odd[m]));
        a[n][m] = _mm256_add_epi32(a[n][m], dot);
      }
    }
  }
};

// 2 pixels x 32 channels (4 ymm), groups of 4 k in the VNNI byte layout.
struct QU8ConvTile2x32c4Avx2Ubsw : avx2::Avx2ConvTile {
  // Blocks of 4 ymm (32 channels): one broadcast serves four ymm of
  // channels, 2 broadcasts per 256 MACs instead of 4 with 2-ymm blocks.
  static constexpr int kBlockVecs = 4;
  static constexpr int kGroupK = 4;
  static constexpr int kGroupVecBytes = kVecBytes;  // 8 channels x 4 bytes (VNNI layout)
  static constexpr int kGatherPixels = 60;
  // M * N accumulators + M weights + ones, a broadcast and a product:
  // M = 4: 2 pixels (8 + 7 ymm; 2 divides ResNet's 4^n-pixel maps);
  // M = 3: 3 (9 + 6); M = 2: 4 (8 + 5); M = 1: 10 (10 + 4).
  static constexpr int tile_pixels(int m) { return m == 4 ? 2 : m == 3 ? 3 : m == 2 ? 4 : 10; }

  template <int N, int M>
  static void group(Vec (&a)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w, int k) {
    const __m256i ones = _mm256_set1_epi16(1);
    __m256i wv[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) wv[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(w + m * kGroupVecBytes));
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m256i xb = _mm256_set1_epi32(int(conv::load_u32(x[n] + k)));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const __m256i pairs = _mm256_maddubs_epi16(xb, wv[m]);  // u8 first, s8 second
        a[n][m] = _mm256_add_epi32(a[n][m], _mm256_madd_epi16(pairs, ones));
      }
    }
  }
};

// 2 pixels x 32 channels (4 ymm), groups of 8 k (two VNNI groups of four).
struct QU8ConvTile2x32c8Avx2UbswS16 : avx2::Avx2ConvTile {
  static constexpr int kBlockVecs = 4;
  static constexpr int kGroupK = 8;
  static constexpr int kGroupVecBytes = 2 * kVecBytes;  // two VNNI groups of four k
  static constexpr int kGatherPixels = 60;
  // M * N accumulators + ones, two broadcasts and two products; the weights
  // are the multiplies' memory operands (two per ymm of channels would not
  // fit in registers): M = 4: 2 pixels (8 + 5 ymm), M = 3: 3 (9 + 5),
  // M = 2: 4 (8 + 5), M = 1: 10 (10 + 5).
  static constexpr int tile_pixels(int m) { return QU8ConvTile2x32c4Avx2Ubsw::tile_pixels(m); }

  template <int N, int M>
  static void group(Vec (&a)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w, int k) {
    const __m256i ones = _mm256_set1_epi16(1);
    auto weights = [w](int m) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(w + m * kVecBytes)); };
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m256i x_lo = _mm256_set1_epi32(int(conv::load_u32(x[n] + k)));
      const __m256i x_hi = _mm256_set1_epi32(int(conv::load_u32(x[n] + k + 4)));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        // k..k+3 are the first group of four (ymm m), k+4..k+7 the second (ymm M + m).
        const __m256i quads =
            _mm256_add_epi16(_mm256_maddubs_epi16(x_lo, weights(m)), _mm256_maddubs_epi16(x_hi, weights(M + m)));
        a[n][m] = _mm256_add_epi32(a[n][m], _mm256_madd_epi16(quads, ones));
      }
    }
  }
};

// madd's s16 layout. conv::set_layout first.
void pack_s16_pairs(PackedConv& c, std::span<const std::int8_t> weights_ohwi) {
  using K = QU8ConvTile4x16c4Avx2Madd;
  const ConvShape& s = c.shape();
  std::size_t total = 0;
  constexpr int kBlock = K::kLanes * K::kBlockVecs;
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    total += std::size_t(c.k_padded) * conv::block_vecs(s.out_c, oc0, K::kBlockVecs, K::kLanes) * K::kLanes * 2;
  }
  c.weights = AlignedBuffer<std::int8_t>(total);
  std::int8_t* dst = c.weights.data();
  auto weight = [&](int oc, int kk) -> std::int16_t { return conv::packed_weight(c, weights_ohwi, oc, kk); };
  for (int oc0 = 0; oc0 < s.out_c; oc0 += kBlock) {
    const int vecs = conv::block_vecs(s.out_c, oc0, K::kBlockVecs, K::kLanes);
    for (int g = 0; g < c.k_padded / 4; ++g)
      for (int m = 0; m < vecs; ++m)
        for (int half = 0; half < 2; ++half)  // even: k 0 and 2 of the group; odd: 1 and 3
          for (int lane = 0; lane < K::kLanes; ++lane) {
            const int oc = oc0 + m * K::kLanes + lane;
            const std::int16_t pair[2] = {weight(oc, g * 4 + half), weight(oc, g * 4 + half + 2)};
            std::memcpy(dst, pair, sizeof pair);
            dst += sizeof pair;
          }
  }
}

// After conv::set_layout<K>: the weights (pack_weights, in K's layout), bias,
// corrections and requantisation lanes of microkernel K.
template <class K, class Pack>
void pack_with(PackedConv& c, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias,
               DotKernel dot, Pack&& pack_weights) {
  c.dot_kernel_ = dot;
  pack_weights();
  conv::finish_pack<K>(c, weights_ohwi, bias);
}

}  // namespace

void pack_conv_avx2_madd(PackedConv& c, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias) {
  using Madd = QU8ConvTile4x16c4Avx2Madd;
  using Ubsw = QU8ConvTile2x32c4Avx2Ubsw;
  using UbswS16 = QU8ConvTile2x32c8Avx2UbswS16;
  // The choice is the layer's: one weight beyond [-64, 64] could saturate a pair sum anywhere it meets 255.
  const int weight_max = max_abs_weight(weights_ohwi);
  const bool ubsw = fits_ubsw(weight_max);
  if (fits_ubsw_s16(c.input_max, weight_max)) {
    // Row taps and im2col pad to groups of eight; a direct layer needs in_c % 8 == 0.
    conv::set_layout<UbswS16>(c, /*row_taps=*/true);
    if (c.tap_bytes % UbswS16::kGroupK == 0) {
      pack_with<UbswS16>(c, weights_ohwi, bias, DotKernel::ubsw_s16,
                         [&] { conv::pack_s8_groups<UbswS16>(c, weights_ohwi); });
      return;
    }
  }
  // The stems: ubsw reads kernel rows in place, madd gathers patches
  // (im2col: a gathered patch serves all four of its 16-channel blocks);
  // each was the faster there (bench/README.md).
  if (ubsw) {
    conv::set_layout<Ubsw>(c, /*row_taps=*/true);
    pack_with<Ubsw>(c, weights_ohwi, bias, DotKernel::ubsw, [&] { conv::pack_s8_groups<Ubsw>(c, weights_ohwi); });
  } else {
    conv::set_layout<Madd>(c, /*row_taps=*/false);
    pack_with<Madd>(c, weights_ohwi, bias, DotKernel::madd, [&] { pack_s16_pairs(c, weights_ohwi); });
  }
}

}  // namespace sparseface
