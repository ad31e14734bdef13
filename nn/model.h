// The network graph the runtime executes, as read from a model file
// (nn/FORMAT.md): tensor shapes, layers in execution order, fp32 weights and
// the optional int8 quantisation parameters. A plain value; the executors
// (nn/network.h, nn/int8_network.h) plan and pack from it once at load.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/result.h"

namespace sparseface::nn {

// One activation at batch 1: channels, height, width. The runtime keeps
// activations channels-innermost (H x W x C); the caller's input and the
// returned outputs are planar C x H x W, as PyTorch's are.
struct TensorShape {
  std::uint32_t c = 0;
  std::uint32_t h = 0;
  std::uint32_t w = 0;
  std::uint64_t elements() const { return std::uint64_t{c} * h * w; }
  bool operator==(const TensorShape&) const = default;
};

enum class LayerKind : std::uint32_t {
  kConv2d = 1,          // weights O x KH x KW x I, bias O, optional fused ReLU
  kAdd = 2,             // two inputs of one shape, optional fused ReLU
  kMaxPool = 3,         // window; padded taps never win
  kAvgPool = 4,         // window; count_include_pad as PyTorch's default
  kGlobalAvgPool = 5,   // C x H x W -> C x 1 x 1
  kFlatten = 6,         // C x 1 x 1 -> C x 1 x 1 (only 1 x 1 inputs: layout-free)
  kFullyConnected = 7,  // C x 1 x 1 -> O x 1 x 1, weights O x C, bias O, optional ReLU
  kL2Normalize = 8,     // x / max(||x||, eps) over channels of a C x 1 x 1 tensor
};

const char* to_string(LayerKind kind);

// Kernel window of convolutions and pools (unused fields are 0 for other
// layers, 1 for strides and dilations).
struct Window {
  std::uint32_t kernel_h = 1, kernel_w = 1;
  std::uint32_t stride_h = 1, stride_w = 1;
  std::uint32_t pad_top = 0, pad_left = 0, pad_bottom = 0, pad_right = 0;
  std::uint32_t dilation_h = 1, dilation_w = 1;
  bool operator==(const Window&) const = default;
};

struct Layer {
  LayerKind kind = LayerKind::kConv2d;
  std::vector<std::uint32_t> inputs;  // tensor indices (1, or 2 for kAdd)
  std::uint32_t output = 0;           // tensor index this layer writes
  Window window;
  bool relu = false;              // conv, fc, add
  bool count_include_pad = true;  // avg pool
  float eps = 0.0f;               // L2 normalise
  // Ranges in Model::weights (conv and fc; 0/0 otherwise).
  std::uint64_t weight_offset = 0, weight_count = 0;
  std::uint64_t bias_offset = 0, bias_count = 0;
  bool operator==(const Layer&) const = default;
};

// Activation quantisation of one tensor: real = scale * (q - zero_point), q
// uint8 in [0, max_code]. max_code is 255 (8-bit activations) or 127 (7-bit:
// what the AVX2-only CPUs' fastest exact kernel needs of a convolution's
// input, fits_ubsw_s16); every layer that writes the tensor clamps there.
struct TensorQuant {
  float scale = 1.0f;
  std::int32_t zero_point = 0;
  std::int32_t max_code = 255;
  bool operator==(const TensorQuant&) const = default;
};

// The int8 section: one TensorQuant per tensor, and per layer the symmetric
// per-output-channel weight scales (empty for layers without weights).
struct QuantParams {
  std::vector<TensorQuant> tensors;
  std::vector<std::vector<float>> weight_scales;
  bool operator==(const QuantParams&) const = default;
};

struct Model {
  std::vector<TensorShape> tensors;    // tensor 0 is the network input
  std::vector<Layer> layers;           // in execution order
  std::vector<std::uint32_t> outputs;  // tensor indices returned by run()
  std::vector<float> weights;          // every layer's weights and biases
  std::optional<QuantParams> quant;
  bool operator==(const Model&) const = default;
};

// The output shape a layer gives for its input shapes, or why it cannot.
Result<TensorShape> infer_output_shape(const Layer& layer, const std::vector<TensorShape>& tensors);

// Every rule a runnable graph obeys (execution order, one producer per
// tensor, shapes, weight ranges, quantisation parameters): kCorrupt with
// the first broken rule named.
Status validate_model(const Model& model);

// Multiply-accumulates of one inference (convs and fully connected layers).
std::uint64_t multiply_accumulates(const Model& model);

}  // namespace sparseface::nn
