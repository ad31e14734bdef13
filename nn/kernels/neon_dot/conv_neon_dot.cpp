// int8 convolution with Armv8.2-A NEON and the dot-product extension (sdot:
// 16 s8 x s8 products summed in fours into 4 int32 lanes per instruction).
// The microkernel alone is this file's: the tiling, padding and folding are
// the shared driver's (conv_driver.h), the weights in its VNNI layout
// (conv_pack.h) with 4-channel vectors; the stems are gathered (im2col).
//
// The tile: N output pixels x M vectors of channels in N*M accumulators; per
// group of four input channels it loads M weight vectors and broadcasts each
// pixel's four input bytes.
//
// Exactness: sdot multiplies signed bytes, so inputs enter as q - 128 (an
// XOR of 0x80, kInputOffset) and the bias absorbs the difference: the
// accumulator is bias + (128 - zp_in) * sum(w) + sum((q - 128) * w), which
// equals the reference's bias + sum((q - zp_in) * w); a padded tap adds its
// correction (zp_in - 128) * w, or reads zp_in (im2col). pack_conv bounds
// every partial sum within int32.
#include <arm_neon.h>

#include <algorithm>
#include <cstring>

#include "nn/kernels/conv_driver.h"
#include "nn/kernels/conv_pack.h"
#include "nn/kernels/conv_packers.h"
#include "nn/kernels/neon_dot/add_neon.h"
#include "nn/kernels/neon_dot/requant_neon.h"

namespace sparseface {
namespace {

// 6 pixels x 16 channels (4 vectors), groups of 4 k.
struct QU8ConvTile6x16c4NeonDot {
  using Vec = int32x4_t;
  static constexpr int kLanes = 4;
  static constexpr int kBlockVecs = 4;
  static constexpr int kGroupK = 4;
  static constexpr int kGroupVecBytes = 16;  // 4 channels x 4 bytes
  static constexpr int kGatherPixels = 24;
  static constexpr int kInputOffset = 128;           // s8 x s8 products of q - 128
  static constexpr bool kWholeTileAtBorders = true;  // sdot accumulates in place
  // About 24 accumulators, leaving registers for M weights and a broadcast
  // (32 in all).
  static constexpr int tile_pixels(int m) { return m == 4 ? 6 : m == 3 ? 8 : 12; }

  static Vec load_i32(const std::int32_t* p) { return vld1q_s32(p); }
  static Vec add_i32(Vec a, Vec b) { return vaddq_s32(a, b); }

  template <int N, int M>
  static void group(Vec (&a)[N][M], const std::uint8_t* const (&x)[N], const std::int8_t* w, int k) {
    int8x16_t wv[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) wv[m] = vld1q_s8(w + m * kGroupVecBytes);
#pragma GCC unroll 12
    for (int n = 0; n < N; ++n) {
      const int8x16_t xb = vreinterpretq_s8_u32(vdupq_n_u32(conv::load_u32(x[n] + k) ^ 0x80808080u));
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) a[n][m] = vdotq_s32(a[n][m], wv[m], xb);
    }
  }

  // requant_neon.h's requantisation per vector; each leaves as its valid
  // channels' bytes.
  template <int M>
  struct Epilogue {
    neon::RequantLanes lanes[M];
    neon::RequantOutput qout;
    int store_bytes[M];

    Epilogue(const PackedConv& c, int oc0)
        : qout{vdupq_n_s32(c.requant.output_zero_point), vdupq_n_s32(c.requant.output_min),
               vdupq_n_s32(c.requant.output_max)} {
      const std::int32_t* rq = c.requant_lanes.data();
      for (int m = 0; m < M; ++m) {
        const int oc = oc0 + m * kLanes;
        lanes[m].multiplier = vld1q_s32(rq + oc);
        lanes[m].neg_right = vld1q_s32(rq + c.oc_padded + oc);
        lanes[m].left = vld1q_s32(rq + 2 * c.oc_padded + oc);
        store_bytes[m] = std::clamp(c.shape().out_c - oc, 0, kLanes);
      }
    }

    template <bool kLeftShifts>
    void store(const Vec (&acc)[M], std::uint8_t* out) const {
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const std::uint32_t bytes = neon::to_bytes(neon::requantize<kLeftShifts>(acc[m], lanes[m], qout));
        std::memcpy(out + m * kLanes, &bytes, std::size_t(store_bytes[m]));
      }
    }
  };

  // The same requantisation, then the residual add (add_neon.h) of those
  // codes (input a) and the skip tensor's (input b) for the same channels.
  using AddLanes = neon::AddLanes;
  static AddLanes make_add_lanes(const AddParams& p) { return neon::make_add_lanes(p); }
  template <int M>
  struct AddEpilogue : Epilogue<M> {
    AddEpilogue(const PackedConv& c, int oc0) : Epilogue<M>(c, oc0) {}

    template <bool kLeftShifts>
    void store_add(const Vec (&acc)[M], const AddLanes& add, const std::uint8_t* skip, std::uint8_t* out) const {
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) {
        const int32x4_t v = neon::requantize<kLeftShifts>(acc[m], this->lanes[m], this->qout);
        std::uint32_t skip_bytes = 0;
        std::memcpy(&skip_bytes, skip + m * kLanes, std::size_t(this->store_bytes[m]));
        const uint16x8_t b16 = vmovl_u8(vreinterpret_u8_u32(vdup_n_u32(skip_bytes)));
        const int32x4_t b = vreinterpretq_s32_u32(vmovl_u16(vget_low_u16(b16)));
        const std::uint32_t bytes = neon::to_bytes(neon::add_codes(v, b, add));
        std::memcpy(out + m * kLanes, &bytes, std::size_t(this->store_bytes[m]));
      }
    }
  };

  // The lanes Epilogue reads: [multiplier | -right shift | left shift] x
  // oc_padded.
  static void pack_requant_lanes(PackedConv& c) {
    const int out_c = c.shape().out_c;
    c.requant_lanes = AlignedBuffer<std::int32_t>(3 * std::size_t(c.oc_padded));
    for (int oc = 0; oc < out_c; ++oc) {
      const QuantizedMultiplier q = c.requant.channels[std::size_t(oc)];
      c.requant_lanes[std::size_t(oc)] = q.multiplier;
      c.requant_lanes[std::size_t(c.oc_padded + oc)] = q.shift < 0 ? q.shift : 0;  // negated right shift
      c.requant_lanes[std::size_t(2 * c.oc_padded + oc)] = q.shift > 0 ? q.shift : 0;
    }
  }
};

}  // namespace

void pack_conv_neon_dot(PackedConv& c, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias) {
  using K = QU8ConvTile6x16c4NeonDot;
  conv::set_layout<K>(c, /*row_taps=*/false);
  conv::pack_s8_groups<K>(c, weights_ohwi);
  conv::finish_pack<K>(c, weights_ohwi, bias);
}

}  // namespace sparseface
