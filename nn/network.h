// The fp32 executor: the accuracy reference for the int8 path. Everything
// is decided at load: weights packed, one activation arena planned from
// tensor lifetimes, scratch sized for the largest layer, output buffers
// made. run() allocates nothing.
//
// Layout: activations are channels-innermost (H x W x C) inside; the input
// the caller gives and the outputs it gets back are planar C x H x W, as
// PyTorch's (and coordinate maps) are.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include "common/result.h"
#include "nn/fp32/layers_f32.h"
#include "nn/model.h"

namespace sparseface::nn {

struct NetworkOptions {
  // Give every tensor bytes of its own so that tensor() can read any of them
  // after a run (calibration and per-layer error reports); costs memory.
  bool keep_every_tensor = false;
  // Int8Network only: 0 uses the file's int8 weight scales; 7 or 8
  // re-derives them from the fp32 weights at that width (weight_scales() in
  // quantize.h), the activation parameters unchanged. 7 lets the AVX2-only
  // path run every layer on its vpmaddubsw kernel (nn/kernels/README.md).
  int weight_bits = 0;
  // Int8Network only: 0 or 8 keeps the file's activation parameters (codes
  // up to each tensor's max_code: 255, or 127 where the file holds 7-bit
  // activations); 7 re-derives those of the 8-bit tensors convolutions read
  // over the same calibrated range with codes in [0, 127], and clamps the
  // layers writing them there (activation_params() in int8_network.h). With 7-bit
  // weights too, the AVX2-only path then adds two vpmaddubsw in s16
  // (DotKernel::ubsw_s16), a quarter fewer multiplies (nn/kernels/README.md).
  int activation_bits = 0;
  // Int8Network only: a convolution whose output only a residual add reads
  // (a ResNet block's second) computes the add in its output stage and
  // writes the add's output (conv_add_u8 in nn/kernels/conv.h): the same
  // bytes as the two layers run apart, one pass over the tensor fewer. The
  // convolution's own output tensor is then never written
  // (Int8Network::tensor_written). Off by default: measured, the fused
  // layers were no faster than the two apart, since the add's cost is its
  // integer arithmetic rather than the pass over a tensor that stays in L2
  // (nn/README.md, "Residual add fused into the convolution").
  bool fuse_residual_add = false;
};

class Network {
 public:
  static Result<Network> create(const Model& model, NetworkOptions options = {});
  static Result<Network> open(const std::filesystem::path& path, NetworkOptions options = {});

  const TensorShape& input_shape() const { return tensors_[0]; }
  std::size_t output_count() const { return outputs_.size(); }
  const TensorShape& output_shape(std::size_t i) const { return tensors_[outputs_[i]]; }

  // One inference on a planar C x H x W input of input_shape(); returns
  // output 0 (planar). kInvalidArgument when the input has the wrong size.
  Result<std::span<const float>> run(std::span<const float> input);
  // Output i of the last run, planar C x H x W.
  std::span<const float> output(std::size_t i) const { return output_buffers_[i]; }
  // Tensor t of the last run, H x W x C (only with keep_every_tensor, or
  // for tensors still alive at the end, such as the outputs).
  std::span<const float> tensor(std::size_t t) const;

  std::size_t arena_bytes() const { return arena_.size() * sizeof(float); }

 private:
  struct Step {
    LayerKind kind;
    std::size_t in0, in1, out;  // float offsets into the arena
    std::size_t layer;          // index into model layers
    std::size_t conv;           // index into convs_ (conv and fc)
  };

  std::vector<TensorShape> tensors_;
  std::vector<Layer> layers_;
  std::vector<std::uint32_t> outputs_;
  std::vector<std::size_t> tensor_offsets_;  // floats
  std::vector<ConvF32> convs_;
  std::vector<Step> steps_;
  std::vector<float> arena_;
  std::vector<float> scratch_;
  std::vector<std::vector<float>> output_buffers_;
};

}  // namespace sparseface::nn
