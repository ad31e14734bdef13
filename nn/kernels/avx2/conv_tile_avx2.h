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

#include "nn/kernels/avx2/add_avx2.h"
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
      if (out_bytes == kFullBytes)
        std::memcpy(out, &bytes, kFullBytes);
      else
        std::memcpy(out, &bytes, std::size_t(out_bytes));
    }
  };

  // The same requantisation to the convolution's codes (clamped in int32
  // instead of after packing: the same values), then the residual add
  // (add_avx2.h) of those codes (input a) and the skip tensor's (input b)
  // for the same channels, packed and stored as Epilogue's bytes are.
  using AddLanes = avx2::AddLanes;
  static AddLanes make_add_lanes(const AddParams& p) { return avx2::make_add_lanes(p); }
  template <int M>
  struct AddEpilogue : Epilogue<M> {
    __m256i zero_point, min, max;  // the convolution's output, int32 lanes

    AddEpilogue(const PackedConv& c, int oc0)
        : Epilogue<M>(c, oc0),
          zero_point(_mm256_set1_epi32(c.requant.output_zero_point)),
          min(_mm256_set1_epi32(c.requant.output_min)),
          max(_mm256_set1_epi32(c.requant.output_max)) {}

    // Out of line, as avx512_vnni's: inlined, its constants crowd the tile's
    // registers.
    template <bool kLeftShifts>
    [[gnu::noinline]] void store_add(const Vec (&acc)[M], const AddLanes& add, const std::uint8_t* skip,
                                     std::uint8_t* out) const {
      constexpr int kBytes = Epilogue<M>::kFullBytes;
      alignas(32) std::uint8_t partial[kBytes];
      const std::uint8_t* b = skip;
      if (this->out_bytes != kBytes) {
        std::memset(partial, 0, kBytes);
        std::memcpy(partial, skip, std::size_t(this->out_bytes));
        b = partial;
      }
      __m256i sum[4];
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        __m256i v = multiply_by_quantized_multiplier<kLeftShifts>(acc[m], this->lanes[m]);
        // Capping v at +-512 changes no code (zp, min, max lie in [0, 255]).
        v = _mm256_min_epi32(_mm256_max_epi32(v, _mm256_set1_epi32(-512)), _mm256_set1_epi32(512));
        v = _mm256_min_epi32(_mm256_max_epi32(_mm256_add_epi32(v, zero_point), min), max);
        const __m256i qb = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(b + 8 * m)));
        sum[m] = avx2::add_sum(v, qb, add);
      }
      __m256i bytes;
      if constexpr (M <= 2) {
        const __m256i second = M == 2 ? sum[1] : sum[0];
        bytes = pack_bytes(sum[0], second, sum[0], second, add.o);
      } else {
        bytes = pack_bytes(sum[0], sum[1], sum[2], M == 4 ? sum[3] : sum[2], add.o);
      }
      if (this->out_bytes == kBytes)
        std::memcpy(out, &bytes, kBytes);
      else
        std::memcpy(out, &bytes, std::size_t(this->out_bytes));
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
