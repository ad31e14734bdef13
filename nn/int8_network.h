// The int8 executor on the nn/kernels API: uint8 activations (per tensor,
// asymmetric), int8 weights (per output channel, symmetric), int32 biases,
// requantised per channel; the scheme of nn/FORMAT.md's QIN8 section. Every
// layer's kernel is packed at load for one Isa; run() allocates nothing and
// gives the same bytes on every Isa.
//
// The input is planar C x H x W float, quantised with tensor 0's parameters
// (q = clamp(x / scale + zp, 0, 255), rounded half up);
// outputs come back planar float: dequantised, except an L2 normalisation's
// output, which is computed in float from its dequantised input (an
// embedding keeps its precision). Average pooling other than global has no
// int8 kernel and is refused at load.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "common/result.h"
#include "nn/kernels/conv.h"
#include "nn/kernels/elementwise.h"
#include "nn/kernels/isa.h"
#include "nn/model.h"
#include "nn/network.h"

namespace sparseface::nn {

// The layer's int8 weights: clamp(round_half_away(w / scale[o]), -127, 127).
std::vector<std::int8_t> quantize_weights(std::span<const float> weights, std::span<const float> scales);
// The biases at scale input_scale * weight_scale[o], rounded half away from
// zero; kOutOfRange when one does not fit int32.
Result<std::vector<std::int32_t>> quantize_bias(std::span<const float> bias, double input_scale,
                                                std::span<const float> weight_scales);

// Whether the int8 network runs this layer in float: a fully connected
// layer whose output is a network output (a regression head; see FloatHead).
bool runs_in_float(const Model& model, const Layer& layer);
// Layer i's largest |int8 weight level| as the runtime derives it from the
// fp32 weights and the int8 section's scales (at most 127, 63 for 7-bit
// weights); 0 for a layer without int8 weights (none, or runs_in_float).
int int8_weight_max(const Model& model, std::size_t layer);

// A tensor's 7-bit parameters from its 8-bit ones: the same range
// [-zp * scale, (255 - zp) * scale] over 127 steps, scale * 255 / 127,
// zero point round(zp * 127 / 255) and max_code 127.
TensorQuant activation_quant_7bit(const TensorQuant& q8);

// Every tensor's activation parameters at a width, from the model's int8
// section: 8 (or 0) as stored; 7, the 8-bit tensors that convolutions read
// (the only ones a kernel gains from: fits_ubsw_s16) re-derived by
// activation_quant_7bit, and the others kept as stored: those only residual
// adds, pools and fully connected layers read (DRNet's head among them: with
// every tensor at 7 bits, commit 04f87ac, the two-pass translation error on
// validation pairs was 0.792 mm, with this rule 0.710, at 8 bits 0.611;
// nn/README.md). A max pool's or flatten's output and input share their
// parameters. A tensor the file already holds at 7 bits stays so at either
// width (`sparseface nn quantize --activation-bits 7` writes such files).
// Empty for a model without an int8 section.
std::vector<TensorQuant> activation_params(const Model& model, int activation_bits);

class Int8Network {
 public:
  // The model must carry an int8 section (sparseface nn quantize adds it).
  static Result<Int8Network> create(const Model& model, Isa isa, NetworkOptions options = {});
  // Isa from SPARSEFACE_NN_ISA, else the CPU's best; with options.weight_bits
  // 0, SPARSEFACE_NN_WEIGHT_BITS=7|8 (if set) re-derives the weights at that
  // width (NetworkOptions::weight_bits), and with options.activation_bits 0,
  // SPARSEFACE_NN_ACTIVATION_BITS=7|8 the activations; another value is an
  // error.
  static Result<Int8Network> create(const Model& model, NetworkOptions options = {});
  static Result<Int8Network> open(const std::filesystem::path& path, NetworkOptions options = {});

  Isa isa() const { return isa_; }
  // Tensor t's parameters as this network runs them (max_code 127 for a tensor at 7 bits).
  const TensorQuant& tensor_quant(std::size_t t) const { return quant_[t]; }
  const TensorShape& input_shape() const { return tensors_[0]; }
  std::size_t output_count() const { return outputs_.size(); }
  const TensorShape& output_shape(std::size_t i) const { return tensors_[outputs_[i]]; }

  Result<std::span<const float>> run(std::span<const float> input);
  std::span<const float> output(std::size_t i) const { return output_buffers_[i]; }

  // Tensor t's uint8 values after a run (H x W x C); with keep_every_tensor
  // every tensor stays readable.
  std::span<const std::uint8_t> tensor(std::size_t t) const;
  // Whether run() writes tensor t: false only for the output of a
  // convolution whose residual add is fused into it
  // (NetworkOptions::fuse_residual_add), which that convolution's step
  // writes instead.
  bool tensor_written(std::size_t t) const { return written_[t]; }
  // How many residual adds run fused into their convolutions.
  std::size_t fused_adds() const { return fused_adds_; }
  // Layer at a time, for per-layer error reports (keep_every_tensor only):
  // quantise a float H x W x C tensor into t, run layer i on what its input
  // tensors hold, read t back as float H x W x C.
  void set_tensor(std::size_t t, std::span<const float> hwc);
  void run_layer(std::size_t i);
  void dequantize_tensor(std::size_t t, std::span<float> hwc) const;

  std::size_t arena_bytes() const { return arena_.size(); }
  // The packed int8 convolutions (and fully connected layers) in execution
  // order: which dot-product kernel each got (PackedConv::dot_kernel()).
  const std::vector<PackedConv>& convolutions() const { return convs_; }

 private:
  struct Step {
    LayerKind kind;
    std::size_t in0 = 0, in1 = 0, out = 0;  // byte offsets into the arena
    std::size_t index = 0;                  // into convs_, adds_, pools_, avgpools_, or layers_ (L2)
    bool float_head = false;                // a fully connected network output, computed in float
    // A convolution with its residual add fused (conv_add_u8): in1 is the
    // add's other input (the skip tensor), out the add's output, add_index
    // into adds_ (the add's parameters with the convolution as input a).
    bool fused_add = false;
    std::size_t add_index = 0;
    bool fused_away = false;  // a residual add its convolution computes
  };
  // A fully connected layer whose output is a network output: its few
  // multiply-accumulates run in float on the dequantised input, because a
  // uint8 output tensor would share one scale across unrelated outputs (a
  // registration head's quaternion, near 1, and its translation, tens of
  // mm, would get steps of about 0.3 each).
  struct FloatHead {
    std::vector<float> weights;  // O x I
    std::vector<float> bias;     // O
  };
  std::vector<FloatHead> float_heads_;

  Isa isa_ = Isa::scalar;
  std::vector<TensorShape> tensors_;
  std::vector<Layer> layers_;
  std::vector<TensorQuant> quant_;
  std::vector<std::uint32_t> outputs_;
  std::vector<std::size_t> offsets_;
  std::vector<PackedConv> convs_;
  std::vector<AddParams> adds_;
  std::vector<PoolShape> pools_;
  std::vector<AvgPoolParams> avgpools_;
  std::vector<Step> steps_;
  std::vector<std::uint8_t> arena_;
  std::vector<bool> written_;  // per tensor: tensor_written
  std::size_t fused_adds_ = 0;
  std::vector<std::byte> scratch_;
  std::vector<std::uint8_t> input_planar_;  // the quantised input before its transpose
  // Per tensor: float values of L2 normalisations' outputs (empty otherwise).
  std::vector<std::vector<float>> float_results_;
  std::vector<std::vector<float>> output_buffers_;
};

}  // namespace sparseface::nn
