#include "nn/model.h"

#include <cmath>
#include <string>

namespace sparseface::nn {

const char* to_string(LayerKind kind) {
  switch (kind) {
    case LayerKind::kConv2d: return "conv2d";
    case LayerKind::kAdd: return "add";
    case LayerKind::kMaxPool: return "max_pool";
    case LayerKind::kAvgPool: return "avg_pool";
    case LayerKind::kGlobalAvgPool: return "global_avg_pool";
    case LayerKind::kFlatten: return "flatten";
    case LayerKind::kFullyConnected: return "fully_connected";
    case LayerKind::kL2Normalize: return "l2_normalize";
  }
  return "unknown";
}

namespace {

Error corrupt(const std::string& what) { return Error{ErrorCode::kCorrupt, what}; }

// Output extent of a window along one axis, or 0 when the window does not fit.
std::uint32_t window_extent(std::uint32_t in, std::uint32_t kernel, std::uint32_t stride, std::uint32_t pad_a,
                            std::uint32_t pad_b, std::uint32_t dilation) {
  const std::uint64_t padded = std::uint64_t{in} + pad_a + pad_b;
  const std::uint64_t span = std::uint64_t{dilation} * (kernel - 1) + 1;
  if (span > padded) return 0;
  return static_cast<std::uint32_t>((padded - span) / stride + 1);
}

Status check_window(const Window& w, bool pool) {
  if (w.kernel_h == 0 || w.kernel_w == 0 || w.kernel_h > 64 || w.kernel_w > 64)
    return corrupt("kernel size out of range");
  if (w.stride_h == 0 || w.stride_w == 0 || w.stride_h > 64 || w.stride_w > 64) return corrupt("stride out of range");
  if (w.dilation_h == 0 || w.dilation_w == 0 || w.dilation_h > 64 || w.dilation_w > 64)
    return corrupt("dilation out of range");
  if (w.pad_top > 64 || w.pad_left > 64 || w.pad_bottom > 64 || w.pad_right > 64)
    return corrupt("padding out of range");
  if (pool && (w.dilation_h != 1 || w.dilation_w != 1)) return corrupt("pools take no dilation");
  // A pool window made only of padding has no defined value.
  if (pool &&
      (w.pad_top >= w.kernel_h || w.pad_bottom >= w.kernel_h || w.pad_left >= w.kernel_w || w.pad_right >= w.kernel_w))
    return corrupt("pool padding must be smaller than the window");
  return ok_status();
}

}  // namespace

Result<TensorShape> infer_output_shape(const Layer& layer, const std::vector<TensorShape>& tensors) {
  const std::size_t want_inputs = layer.kind == LayerKind::kAdd ? 2 : 1;
  if (layer.inputs.size() != want_inputs)
    return corrupt(std::string(to_string(layer.kind)) + " needs " + std::to_string(want_inputs) + " input(s)");
  for (std::uint32_t t : layer.inputs)
    if (t >= tensors.size()) return corrupt("input tensor " + std::to_string(t) + " does not exist");
  if (layer.output >= tensors.size())
    return corrupt("output tensor " + std::to_string(layer.output) + " does not exist");
  const TensorShape in = tensors[layer.inputs[0]];
  const TensorShape out = tensors[layer.output];
  const Window& w = layer.window;
  switch (layer.kind) {
    case LayerKind::kConv2d:
    case LayerKind::kMaxPool:
    case LayerKind::kAvgPool: {
      const bool pool = layer.kind != LayerKind::kConv2d;
      if (Status s = check_window(w, pool); !s) return s.error();
      const std::uint32_t oh = window_extent(in.h, w.kernel_h, w.stride_h, w.pad_top, w.pad_bottom, w.dilation_h);
      const std::uint32_t ow = window_extent(in.w, w.kernel_w, w.stride_w, w.pad_left, w.pad_right, w.dilation_w);
      if (oh == 0 || ow == 0) return corrupt("window larger than its padded input");
      return TensorShape{pool ? in.c : out.c, oh, ow};
    }
    case LayerKind::kAdd: {
      if (tensors[layer.inputs[1]] != in) return corrupt("add of tensors with different shapes");
      return in;
    }
    case LayerKind::kGlobalAvgPool: return TensorShape{in.c, 1, 1};
    case LayerKind::kFlatten:
    case LayerKind::kL2Normalize:
      if (in.h != 1 || in.w != 1) return corrupt(std::string(to_string(layer.kind)) + " needs a C x 1 x 1 input");
      return in;
    case LayerKind::kFullyConnected:
      if (in.h != 1 || in.w != 1) return corrupt("fully_connected needs a C x 1 x 1 input");
      return TensorShape{out.c, 1, 1};
  }
  return corrupt("unknown layer kind " + std::to_string(static_cast<std::uint32_t>(layer.kind)));
}

Status validate_model(const Model& model) {
  constexpr std::uint32_t kMaxDim = 1u << 14;
  if (model.tensors.empty()) return corrupt("no tensors");
  if (model.layers.empty()) return corrupt("no layers");
  for (std::size_t t = 0; t < model.tensors.size(); ++t) {
    const TensorShape s = model.tensors[t];
    if (s.c == 0 || s.h == 0 || s.w == 0 || s.c > kMaxDim || s.h > kMaxDim || s.w > kMaxDim ||
        s.elements() > (1ull << 28))
      return corrupt("tensor " + std::to_string(t) + " has an impossible shape");
  }
  // Tensor 0 is given; every other tensor is written by exactly one layer
  // before any layer reads it.
  std::vector<bool> defined(model.tensors.size(), false);
  defined[0] = true;
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    const Layer& layer = model.layers[i];
    const std::string where = "layer " + std::to_string(i) + " (" + to_string(layer.kind) + "): ";
    Result<TensorShape> shape = infer_output_shape(layer, model.tensors);
    if (!shape) return corrupt(where + shape.error().message);
    for (std::uint32_t t : layer.inputs)
      if (!defined[t]) return corrupt(where + "reads tensor " + std::to_string(t) + " before it is written");
    if (defined[layer.output]) return corrupt(where + "writes tensor " + std::to_string(layer.output) + " twice");
    defined[layer.output] = true;
    if (*shape != model.tensors[layer.output]) return corrupt(where + "output shape does not follow from its input");
    const bool has_weights = layer.kind == LayerKind::kConv2d || layer.kind == LayerKind::kFullyConnected;
    if (has_weights) {
      const TensorShape in = model.tensors[layer.inputs[0]];
      const std::uint64_t out_c = model.tensors[layer.output].c;
      const std::uint64_t per_out = std::uint64_t{layer.window.kernel_h} * layer.window.kernel_w * in.c;
      if (layer.kind == LayerKind::kFullyConnected && layer.window != Window{})
        return corrupt(where + "fully connected layers have no window");
      if (layer.weight_count != out_c * per_out) return corrupt(where + "weight count does not match its shape");
      if (layer.bias_count != out_c) return corrupt(where + "bias count does not match its output channels");
      if (layer.weight_offset > model.weights.size() ||
          layer.weight_count > model.weights.size() - layer.weight_offset || layer.bias_offset > model.weights.size() ||
          layer.bias_count > model.weights.size() - layer.bias_offset)
        return corrupt(where + "weights lie outside the weight section");
    } else if (layer.weight_count != 0 || layer.bias_count != 0) {
      return corrupt(where + "has weights it cannot use");
    }
    if (layer.relu && layer.kind != LayerKind::kConv2d && layer.kind != LayerKind::kFullyConnected &&
        layer.kind != LayerKind::kAdd)
      return corrupt(where + "cannot fuse a ReLU");
    if (layer.kind == LayerKind::kL2Normalize && !(layer.eps >= 0.0f && std::isfinite(layer.eps)))
      return corrupt(where + "eps must be finite and not negative");
  }
  for (std::size_t t = 1; t < model.tensors.size(); ++t)
    if (!defined[t]) return corrupt("tensor " + std::to_string(t) + " is never written");
  if (model.outputs.empty()) return corrupt("no outputs");
  for (std::uint32_t t : model.outputs)
    if (t >= model.tensors.size()) return corrupt("output tensor " + std::to_string(t) + " does not exist");
  for (float v : model.weights)
    if (!std::isfinite(v)) return corrupt("a weight is not finite");
  if (model.quant) {
    const QuantParams& q = *model.quant;
    if (q.tensors.size() != model.tensors.size()) return corrupt("int8 section: one (scale, zero point) per tensor");
    for (std::size_t t = 0; t < q.tensors.size(); ++t) {
      const TensorQuant tq = q.tensors[t];
      if (!(tq.scale > 0.0f && std::isfinite(tq.scale)) || tq.max_code < 1 || tq.max_code > 255 || tq.zero_point < 0 ||
          tq.zero_point > tq.max_code)
        return corrupt("int8 section: tensor " + std::to_string(t) +
                       " has an impossible scale, largest code or zero point (0 <= zero point <= largest code <= 255)");
    }
    if (q.weight_scales.size() != model.layers.size()) return corrupt("int8 section: one scale list per layer");
    for (std::size_t i = 0; i < model.layers.size(); ++i) {
      const Layer& layer = model.layers[i];
      const bool has_weights = layer.kind == LayerKind::kConv2d || layer.kind == LayerKind::kFullyConnected;
      const std::size_t want = has_weights ? model.tensors[layer.output].c : 0;
      if (q.weight_scales[i].size() != want)
        return corrupt("int8 section: layer " + std::to_string(i) + " needs one weight scale per output channel");
      for (float s : q.weight_scales[i])
        if (!(s > 0.0f && std::isfinite(s)))
          return corrupt("int8 section: layer " + std::to_string(i) + " has an impossible weight scale");
    }
  }
  return ok_status();
}

std::uint64_t multiply_accumulates(const Model& model) {
  std::uint64_t total = 0;
  for (const Layer& layer : model.layers)
    if (layer.kind == LayerKind::kConv2d || layer.kind == LayerKind::kFullyConnected) {
      const TensorShape out = model.tensors[layer.output];
      total += std::uint64_t{out.h} * out.w * layer.weight_count;
    }
  return total;
}

}  // namespace sparseface::nn
