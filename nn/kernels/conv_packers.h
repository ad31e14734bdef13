// Internal: one packer per Isa. pack_conv() (conv.cpp) has checked every
// argument and filled the common fields of `conv`; a packer fills the
// Isa-specific ones (weights, bias, requant_lanes, scratch_bytes_, kernel).
// Only the packers of the paths built into this binary exist.
#pragma once

#include <cstdint>
#include <span>

#include "nn/kernels/conv.h"

namespace sparseface {

void pack_conv_scalar(PackedConv& conv, std::span<const std::int8_t> weights_ohwi, std::span<const std::int32_t> bias);
void pack_conv_avx512_vnni(PackedConv& conv, std::span<const std::int8_t> weights_ohwi,
                           std::span<const std::int32_t> bias);
void pack_conv_avx2_madd(PackedConv& conv, std::span<const std::int8_t> weights_ohwi,
                         std::span<const std::int32_t> bias);
void pack_conv_avx2_vnni(PackedConv& conv, std::span<const std::int8_t> weights_ohwi,
                         std::span<const std::int32_t> bias);
void pack_conv_neon_dot(PackedConv& conv, std::span<const std::int8_t> weights_ohwi,
                        std::span<const std::int32_t> bias);

// Per output channel sum of the weights (OHWI), for folding zp_in * sum(w)
// into the bias at pack time.
inline std::int32_t weight_sum(std::span<const std::int8_t> weights_ohwi, std::size_t per_channel, int out_channel) {
  std::int32_t sum = 0;
  const std::int8_t* w = weights_ohwi.data() + std::size_t(out_channel) * per_channel;
  for (std::size_t i = 0; i < per_channel; ++i) sum += w[i];
  return sum;
}

}  // namespace sparseface
