// What the ymm convolution microkernels share (avx2_vnni/, avx2_madd/): the
// vector type and its int32 ops, and the epilogue of a block (AVX2
// requantisation of M ymm to M * 8 bytes, one store per pixel) with its
// lanes packed as [multiplier | right shift | left shift] x oc_padded. Each
// microkernel derives from Avx2ConvTile and adds its dot product of one
// group (conv_driver.h's concept).
//
// Internal linkage: included by files built with different -m flags (see
// requant_avx2.h).
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "nn/kernels/avx2/requant_avx2.h"
#include "nn/kernels/conv.h"

namespace sparseface::avx2 {
namespace {

struct Avx2ConvTile {
  using Vec = __m256i;
  static constexpr int kLanes = 8;
  static constexpr int kVecBytes = 32;
  static constexpr int kInputOffset = 0;  // u8 x s8 products
  // avx2_madd's products are added with vpaddd (one cycle), so one-pixel
  // tiles at the borders cost no latency; vpdpbusd's do (the VNNI tile).
  static constexpr bool kWholeTileAtBorders = false;

  static Vec load_i32(const std::int32_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
  static Vec add_i32(Vec a, Vec b) { return _mm256_add_epi32(a, b); }

  // Requantisation constants made once per block (RequantLanes); 32
  // channels leave as one 32-byte store.
  template <int M>
  struct Epilogue {
    static constexpr int kFullBytes = M * kLanes;
    RequantLanes lanes[M];
    RequantOutput qout;
    int out_bytes;  // fewer than kFullBytes only in the last block of an out_c not a multiple of it

    Epilogue(const PackedConv& c, int oc0)
        : qout(make_output(c.requant.output_zero_point, c.requant.output_min, c.requant.output_max)),
          out_bytes(std::min(c.shape().out_c - oc0, kFullBytes)) {
      const std::int32_t* rq = c.requant_lanes.data();
      for (int m = 0; m < M; ++m) {
        const int oc = oc0 + m * kLanes;
        lanes[m] = make_lanes(load_i32(rq + oc), load_i32(rq + c.oc_padded + oc), load_i32(rq + 2 * c.oc_padded + oc));
      }
    }

    template <bool kLeftShifts>
    void store(const Vec (&acc)[M], std::uint8_t* out) const {
      const __m256i bytes = requantize_bytes<M, kLeftShifts>(acc, lanes, qout);
      if (out_bytes == kFullBytes) std::memcpy(out, &bytes, kFullBytes);
      else std::memcpy(out, &bytes, std::size_t(out_bytes));
    }
  };

  // The lanes Epilogue reads. conv::set_layout first (oc_padded).
  static void pack_requant_lanes(PackedConv& c) {
    const int out_c = c.shape().out_c;
    c.requant_lanes = AlignedBuffer<std::int32_t>(3 * std::size_t(c.oc_padded));
    for (int oc = 0; oc < out_c; ++oc) {
      const QuantizedMultiplier q = c.requant.channels[std::size_t(oc)];
      c.requant_lanes[std::size_t(oc)] = q.multiplier;
      c.requant_lanes[std::size_t(c.oc_padded + oc)] = q.shift < 0 ? -q.shift : 0;
      c.requant_lanes[std::size_t(2 * c.oc_padded + oc)] = q.shift > 0 ? q.shift : 0;
    }
  }
};

}  // namespace
}  // namespace sparseface::avx2
