// The fp32 path's one matrix product, C = A * B + bias (optional ReLU), with
// B packed once at load into panels of kGemmPanel columns. Convolutions
// (im2col rows as A) and fully connected layers (one row) both use it.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace sparseface::nn {

inline constexpr std::size_t kGemmPanel = 16;  // columns per packed panel
inline constexpr std::size_t kGemmRows = 6;    // rows per micro-tile

// B (K x N) as panels: panel p holds columns [16p, 16p + 16) as K rows of
// 16 floats, zero beyond N; bias padded the same way.
struct PackedGemmB {
  std::size_t k = 0, n = 0;
  std::vector<float> panels;
  std::vector<float> bias;
};

// From weights stored O x K (output-major, as the model file holds them):
// B = W transposed.
PackedGemmB pack_gemm_b(std::span<const float> weights_ok, std::span<const float> bias, std::size_t out, std::size_t k);

// C[m x n] (row stride ldc) = A[m x k] (row stride lda) * B + bias, then
// max(0, .) if relu.
void gemm_f32(const float* a, std::size_t lda, std::size_t m, const PackedGemmB& b, bool relu, float* c,
              std::size_t ldc);

}  // namespace sparseface::nn
