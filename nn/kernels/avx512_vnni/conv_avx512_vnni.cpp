// int8 convolution with AVX-512 VNNI (vpdpbusd: 64 u8 x s8 products summed in
// fours into 16 int32 lanes per instruction). The microkernel alone is this
// file's: the tiling (blocks, pixel tiles, in place, kernel-row taps for the
// stems, im2col with dilation), the padding and the zero point's folding are
// the shared driver's (conv_driver.h), the weights in its VNNI layout
// (conv_pack.h) with 16-channel zmm.
//
// The tile: N output pixels x M zmm of channels in N*M accumulators; per
// group of four input channels it loads M weight vectors and broadcasts each
// pixel's four input bytes. Blocks of 64 channels (6-pixel tiles) for every
// layer: 32-channel blocks with 12-pixel tiles were nowhere faster
// (nn/kernels/README.md).
//
// Exactness: vpdpbusd sums u8 * s8 without saturation, so the accumulator is
// bias - zp_in * sum(w) + sum(q * w), which equals the reference's
// bias + sum((q - zp_in) * w) (padded taps add zp_in * w - zp_in * w = 0);
// pack_conv bounds every partial sum within int32.
#include <immintrin.h>

#include <algorithm>
#include <vector>

#include "nn/kernels/avx512_vnni/add_avx512.h"
#include "nn/kernels/avx512_vnni/requant_avx512.h"
#include "nn/kernels/conv_driver.h"
#include "nn/kernels/conv_pack.h"
#include "nn/kernels/conv_packers.h"

namespace sparseface {
namespace {

// 6 pixels x 64 channels (4 zmm), groups of 4 k.
struct QU8ConvTile6x64c4Avx512Vnni {
  using Vec = __m512i;
  static constexpr int kLanes = 16;
  static constexpr int kBlockVecs = 4;
  static constexpr int kGroupK = 4;
  static constexpr int kGroupVecBytes = 64;  // 16 channels x 4 bytes
  static constexpr int kGatherPixels = 24;
  static constexpr int kInputOffset = 0;             // u8 x s8 products
  static constexpr bool kWholeTileAtBorders = true;  // vpdpbusd accumulates in place
  // About 24 accumulators, leaving registers for M weights and a broadcast.
  static constexpr int tile_pixels(int m) { return m == 4 ? 6 : m == 3 ? 8 : 12; }

  static Vec load_i32(const std::int32_t* p) { return _mm512_loadu_si512(p); }
  static Vec add_i32(Vec a, Vec b) { return _mm512_add_epi32(a, b); }

  template <int N, int M>
  static void group(Vec (&a)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w, int k) {
    __m512i wv[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) wv[m] = _mm512_load_si512(w + m * kGroupVecBytes);
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const __m512i xb = _mm512_set1_epi32(int(conv::load_u32(x[n] + k)));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) a[n][m] = _mm512_dpbusd_epi32(a[n][m], xb, wv[m]);
    }
  }

  // The fused requantisation (requant_avx512.h), its table made once per
  // block; each zmm leaves as 16 bytes under a mask of the valid channels.
  template <int M>
  struct Epilogue {
    avx512::FusedRequantLanes lanes[M];
    avx512::RequantOutput qout;
    __mmask16 store_mask[M];

    Epilogue(const PackedConv& c, int oc0)
        : qout{_mm512_set1_epi32(c.requant.output_zero_point), _mm512_set1_epi32(c.requant.output_min),
               _mm512_set1_epi32(c.requant.output_max)} {
      const std::int32_t* rq = c.requant_lanes.data();
      for (int m = 0; m < M; ++m) {
        const int oc = oc0 + m * kLanes;
        lanes[m] = avx512::load_fused_lanes(rq + std::size_t(oc / kLanes) * avx512::kFusedVectors * kLanes);
        const int valid = std::clamp(c.shape().out_c - oc, 0, kLanes);
        store_mask[m] = __mmask16((1u << valid) - 1u);
      }
    }

    template <bool kLeftShifts>
    void store(const Vec (&acc)[M], std::uint8_t* out) const {
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const __m512i v = avx512::requantize_fused<kLeftShifts>(acc[m], lanes[m], qout);
        _mm_mask_storeu_epi8(out + m * kLanes, store_mask[m], _mm512_cvtepi32_epi8(v));
      }
    }
  };

  // The same requantisation, then the residual add (add_avx512.h) of those
  // codes (input a) and the skip tensor's (input b) for the same channels.
  using AddLanes = avx512::AddLanes;
  static AddLanes make_add_lanes(const AddParams& p) { return avx512::make_add_lanes(p); }
  template <int M>
  struct AddEpilogue : Epilogue<M> {
    AddEpilogue(const PackedConv& c, int oc0) : Epilogue<M>(c, oc0) {}

    // Out of line: inlined, its constants' registers made GCC 12 allocate the
    // tile's reduction worse (figures: nn/README.md, "Residual add fused into
    // the convolution").
    template <bool kLeftShifts>
    [[gnu::noinline]] void store_add(const Vec (&acc)[M], const AddLanes& add, const std::uint8_t* skip,
                                     std::uint8_t* out) const {
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const __m512i v = avx512::requantize_fused<kLeftShifts>(acc[m], this->lanes[m], this->qout);
        const __m512i b = _mm512_cvtepu8_epi32(_mm_maskz_loadu_epi8(this->store_mask[m], skip + m * kLanes));
        const __m512i sum = avx512::add_codes(v, b, add);
        _mm_mask_storeu_epi8(out + m * kLanes, this->store_mask[m], _mm512_cvtepi32_epi8(sum));
      }
    }
  };

  // The table Epilogue reads: avx512::kFusedVectors zmm per 16 channels.
  static void pack_requant_lanes(PackedConv& c) {
    const int out_c = c.shape().out_c;
    c.requant_lanes = AlignedBuffer<std::int32_t>(std::size_t(avx512::kFusedVectors) * c.oc_padded);
    std::vector<std::int32_t> multipliers(std::size_t(c.oc_padded), 0), shifts(std::size_t(c.oc_padded), 0);
    for (int oc = 0; oc < out_c; ++oc) {
      const QuantizedMultiplier q = c.requant.channels[std::size_t(oc)];
      multipliers[std::size_t(oc)] = q.multiplier;
      shifts[std::size_t(oc)] = q.shift;
    }
    for (int oc = 0; oc < c.oc_padded; oc += kLanes) {
      avx512::fill_fused_lanes(multipliers.data() + oc, shifts.data() + oc,
                               c.requant_lanes.data() + std::size_t(oc / kLanes) * avx512::kFusedVectors * kLanes);
    }
  }
};

}  // namespace

void pack_conv_avx512_vnni(PackedConv& c, std::span<const std::int8_t> weights_ohwi,
                           std::span<const std::int32_t> bias) {
  using K = QU8ConvTile6x64c4Avx512Vnni;
  // The stems read kernel rows in place (im2col only with dilation).
  conv::set_layout<K>(c, /*row_taps=*/true);
  conv::pack_s8_groups<K>(c, weights_ohwi);
  conv::finish_pack<K>(c, weights_ohwi, bias);
}

}  // namespace sparseface
