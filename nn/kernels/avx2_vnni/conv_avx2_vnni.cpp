// int8 convolution with AVX2 + AVX-VNNI (VEX vpdpbusd on ymm: 32 u8 x s8
// products summed in fours into 8 int32 lanes per instruction). The
// microkernel alone is this file's: the tiling, padding and folding are the
// shared driver's (conv_driver.h), the weights in its VNNI layout
// (conv_pack.h), the requantisation avx2/'s (conv_tile_avx2.h).
//
// The tile: N output pixels x M ymm of channels in N*M accumulators; per
// group of four input channels it loads M weight vectors and broadcasts
// each pixel's four input bytes.
//
// Exactness: vpdpbusd sums u8 * s8 without saturation, so the accumulator is
// bias - zp_in * sum(w) + sum(q * w), which equals the reference's
// bias + sum((q - zp_in) * w) (padded taps add zp_in * w - zp_in * w = 0);
// pack_conv bounds every partial sum within int32.
#include <immintrin.h>

#include "nn/kernels/avx2/conv_tile_avx2.h"
#include "nn/kernels/conv_driver.h"
#include "nn/kernels/conv_pack.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {

// 6 pixels x 16 channels (2 ymm), groups of 4 k.
struct QU8ConvTile6x16c4Avx2Vnni : avx2::Avx2ConvTile {
  static constexpr int kBlockVecs = 2;
  static constexpr int kGroupK = 4;
  static constexpr int kGroupVecBytes = kVecBytes;  // 8 channels x 4 bytes
  static constexpr int kGatherPixels = 24;
  static constexpr bool kWholeTileAtBorders = true;  // vpdpbusd accumulates in place
  // 12 accumulators, leaving registers for M weights and a broadcast.
  static constexpr int tile_pixels(int m) { return m == 2 ? 6 : 12; }

  template <int N, int M>
  static void group(Vec (&a)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w, int k) {
    __m256i wv[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) wv[m] = _mm256_load_si256(reinterpret_cast<const __m256i*>(w + m * kGroupVecBytes));
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m256i xb = _mm256_set1_epi32(int(conv::load_u32(x[n] + k)));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) a[n][m] = _mm256_dpbusd_avx_epi32(a[n][m], xb, wv[m]);
    }
  }
};

}  // namespace

void pack_conv_avx2_vnni(PackedConv& c, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias) {
  using K = QU8ConvTile6x16c4Avx2Vnni;
  // im2col for the stems, as before row taps came to the driver: the choice
  // has not been measured on an AVX-VNNI CPU (avx512_vnni reads rows).
  conv::set_layout<K>(c, /*row_taps=*/false);
  conv::pack_s8_groups<K>(c, weights_ohwi);
  conv::finish_pack<K>(c, weights_ohwi, bias);
}

}  // namespace sparseface
