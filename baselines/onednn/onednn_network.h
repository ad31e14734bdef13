// oneDNN's int8 path (Debian's libdnnl 2.6) running a whole nn::Model: the
// reference the int8 runtime (nn/int8_network.h) is measured against in
// issue 3. The same graph, the same int8 weights, biases and scales
// (nn::quantize_weights, nn::quantize_bias, the QIN8 section's tensor
// parameters), built once as a chain of oneDNN primitives:
//
// - conv2d and the int8 fully connected layers: int8 convolutions, u8
//   activations with their zero points as oneDNN zero-point attributes, s8
//   weights with per-output-channel output scales, s32 bias, fused ReLU as
//   an eltwise post-op (where our runtime fuses it);
// - a residual add whose one input is a convolution read by nothing else:
//   that convolution's sum post-op (scale and zero point of the other
//   input), written in place over the other input, the add's ReLU after it
//   (oneDNN's own fusion, which our runtime does not do); other adds, or all
//   with fuse_residual_add off, a binary primitive with input scales;
// - max pooling and global average pooling: pooling primitives (the latter
//   requantising through an eltwise_linear post-op);
// - flatten: nothing (the same memory);
// - a fully connected network output: as in our runtime, in float on the
//   dequantised input with the fp32 weights (a reorder, an f32 inner
//   product);
// - L2 normalisation: in float as ours (dequantising reorder, squares, a
//   sum reduction with sqrt and max(., eps) post-ops, a division: oneDNN's
//   lp-norm reductions have reference kernels only).
//
// Activations use format `any`, so each producer picks its layout; only the
// network input (quantised from planar float) and the outputs (dequantised
// to planar float) are reordered. Every primitive, weight reorder and
// buffer is made in create(); the activations share one arena planned by
// nn::plan_arena; run() only executes primitives. oneDNN runs one OpenMP
// thread (create() and run() set it for the calling thread).
//
// Rounding differs from ours (oneDNN requantises in float, rounding to
// nearest even), so outputs agree within a few quanta, not bit for bit.
// Windowed average pooling is refused, as our int8 runtime refuses it.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "nn/model.h"

namespace sparseface {

struct OnednnOptions {
  // true: residual adds become sum post-ops where the graph allows (oneDNN at
  // its best); false: every add is a binary primitive, one pass per add as
  // in our runtime, to see what the fusion is worth.
  bool fuse_residual_add = true;
};

// One executed primitive.
struct OnednnStep {
  std::vector<std::size_t> layers;  // model layers it carries out (empty: the input or an output reorder)
  std::string primitive;            // "convolution", "convolution+sum", "pooling", "reorder", ...
  std::string implementation;       // oneDNN's name for the kernel it chose, e.g. "jit_int8:avx512_core_vnni"
};

class OnednnNetwork {
 public:
  // The model must carry an int8 section. kInvalidArgument for a graph this
  // mapping cannot run, or when oneDNN refuses a primitive (its message).
  static Result<OnednnNetwork> create(const nn::Model& model, OnednnOptions options = {});

  OnednnNetwork(OnednnNetwork&&) noexcept;
  OnednnNetwork& operator=(OnednnNetwork&&) noexcept;
  ~OnednnNetwork();

  const nn::TensorShape& input_shape() const;
  std::size_t output_count() const;
  const nn::TensorShape& output_shape(std::size_t i) const;

  // One inference on a planar C x H x W float input; returns output 0
  // (planar float, as Int8Network::run). kInvalidArgument on a wrong size.
  Result<std::span<const float>> run(std::span<const float> input);
  std::span<const float> output(std::size_t i) const;

  // The primitives in execution order: the input reorder first, the output
  // reorders last. run_step(i) executes step i alone on whatever its inputs
  // hold (after a run() whose input is still alive), for per-layer timing.
  const std::vector<OnednnStep>& steps() const;
  void run_step(std::size_t i);

  std::size_t arena_bytes() const;

 private:
  struct State;
  explicit OnednnNetwork(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// "2.6.3": the version of the oneDNN library loaded at run time.
std::string onednn_version();

}  // namespace sparseface
