// One activation arena per network, planned at load: each tensor lives from
// the layer that writes it to the last layer that reads it (network outputs
// to the end), and tensors whose lives overlap never share bytes. Shared by
// the fp32 and int8 executors.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "nn/model.h"

namespace sparseface::nn {

struct ArenaPlan {
  std::vector<std::size_t> offsets;  // per tensor, in bytes, aligned to kArenaAlignment
  std::size_t bytes = 0;             // the arena's size
};

inline constexpr std::size_t kArenaAlignment = 64;

// `tensor_bytes` has one size per model tensor. With `share` false every
// tensor gets bytes of its own (so all of them can be read after a run, as
// quantisation's calibration does).
// `written_at`, empty or one entry per tensor, moves a tensor's first step
// earlier where it is smaller than the layer that writes it (kNotEarlier
// elsewhere): the int8 executor's fused residual add writes the add's output
// during the convolution's step.
inline constexpr std::size_t kNotEarlier = static_cast<std::size_t>(-1);
ArenaPlan plan_arena(const Model& model, std::span<const std::size_t> tensor_bytes, bool share = true,
                     std::span<const std::size_t> written_at = {});

}  // namespace sparseface::nn
