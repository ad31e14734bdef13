// The fp32 path's layers on channels-innermost (H x W x C) tensors at batch
// 1. Plain reference-quality loops except convolution, which goes through
// im2col blocks and the packed GEMM. None allocates.
#pragma once

#include <cstddef>

#include "nn/fp32/gemm_f32.h"
#include "nn/model.h"

namespace sparseface::nn {

struct ConvF32 {
  TensorShape in, out;
  Window window;
  bool relu = false;
  bool direct = false;         // 1x1, stride 1, no padding: the input is already A
  std::size_t block_rows = 0;  // output pixels per im2col block
  PackedGemmB b;
};

// Packs the weights (O x KH x KW x I) and picks the im2col block size.
ConvF32 make_conv_f32(const Layer& layer, const Model& model);
// Floats of scratch the conv needs (its im2col block).
std::size_t conv_f32_scratch(const ConvF32& conv);
void conv_f32(const ConvF32& conv, const float* in, float* out, float* scratch);

void add_f32(const float* a, const float* b, std::size_t n, bool relu, float* out);
void max_pool_f32(const TensorShape& in, const TensorShape& out, const Window& w, const float* x, float* y);
void avg_pool_f32(const TensorShape& in, const TensorShape& out, const Window& w, bool count_include_pad,
                  const float* x, float* y);
void global_avg_pool_f32(const TensorShape& in, const float* x, float* y);
void l2_normalize_f32(std::size_t n, float eps, const float* x, float* y);

}  // namespace sparseface::nn
