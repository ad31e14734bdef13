#include "nn/network.h"

#include <algorithm>

#include "nn/arena_plan.h"
#include "nn/model_file.h"

namespace sparseface::nn {
namespace {

// Planar C x H x W <-> channels-innermost H x W x C.
void planar_to_hwc(const TensorShape& s, const float* src, float* dst) {
  const std::size_t pixels = std::size_t{s.h} * s.w;
  for (std::size_t c = 0; c < s.c; ++c)
    for (std::size_t p = 0; p < pixels; ++p) dst[p * s.c + c] = src[c * pixels + p];
}

void hwc_to_planar(const TensorShape& s, const float* src, float* dst) {
  const std::size_t pixels = std::size_t{s.h} * s.w;
  for (std::size_t c = 0; c < s.c; ++c)
    for (std::size_t p = 0; p < pixels; ++p) dst[c * pixels + p] = src[p * s.c + c];
}

}  // namespace

Result<Network> Network::create(const Model& model, NetworkOptions options) {
  if (Status s = validate_model(model); !s) return Error{ErrorCode::kInvalidArgument, s.error().message};
  Network net;
  net.tensors_ = model.tensors;
  net.layers_ = model.layers;
  net.outputs_ = model.outputs;
  std::vector<std::size_t> bytes;
  for (const TensorShape& t : model.tensors) bytes.push_back(t.elements() * sizeof(float));
  const ArenaPlan plan = plan_arena(model, bytes, !options.keep_every_tensor);
  for (std::size_t offset : plan.offsets) net.tensor_offsets_.push_back(offset / sizeof(float));
  net.arena_.assign(plan.bytes / sizeof(float), 0.0f);

  std::size_t scratch = 0;
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    const Layer& layer = model.layers[i];
    Step step{layer.kind,
              net.tensor_offsets_[layer.inputs[0]],
              layer.inputs.size() > 1 ? net.tensor_offsets_[layer.inputs[1]] : 0,
              net.tensor_offsets_[layer.output],
              i,
              0};
    if (layer.kind == LayerKind::kConv2d || layer.kind == LayerKind::kFullyConnected) {
      step.conv = net.convs_.size();
      net.convs_.push_back(make_conv_f32(layer, model));
      scratch = std::max(scratch, conv_f32_scratch(net.convs_.back()));
    }
    net.steps_.push_back(step);
  }
  net.scratch_.assign(std::max<std::size_t>(scratch, 1), 0.0f);
  for (std::uint32_t t : model.outputs) net.output_buffers_.emplace_back(model.tensors[t].elements(), 0.0f);
  return net;
}

Result<Network> Network::open(const std::filesystem::path& path, NetworkOptions options) {
  Result<Model> model = read_model(path);
  if (!model) return model.error();
  return create(*model, options);
}

std::span<const float> Network::tensor(std::size_t t) const {
  return std::span(arena_).subspan(tensor_offsets_[t], tensors_[t].elements());
}

Result<std::span<const float>> Network::run(std::span<const float> input) {
  if (input.size() != tensors_[0].elements())
    return Error{ErrorCode::kInvalidArgument, "network input has " + std::to_string(input.size()) +
                                                  " values, the model takes " + std::to_string(tensors_[0].elements())};
  float* arena = arena_.data();
  planar_to_hwc(tensors_[0], input.data(), arena + tensor_offsets_[0]);
  for (const Step& step : steps_) {
    const Layer& layer = layers_[step.layer];
    const TensorShape& in = tensors_[layer.inputs[0]];
    const TensorShape& out = tensors_[layer.output];
    const float* x = arena + step.in0;
    float* y = arena + step.out;
    switch (step.kind) {
      case LayerKind::kConv2d:
      case LayerKind::kFullyConnected: conv_f32(convs_[step.conv], x, y, scratch_.data()); break;
      case LayerKind::kAdd: add_f32(x, arena + step.in1, out.elements(), layer.relu, y); break;
      case LayerKind::kMaxPool: max_pool_f32(in, out, layer.window, x, y); break;
      case LayerKind::kAvgPool: avg_pool_f32(in, out, layer.window, layer.count_include_pad, x, y); break;
      case LayerKind::kGlobalAvgPool: global_avg_pool_f32(in, x, y); break;
      case LayerKind::kFlatten: std::copy(x, x + in.elements(), y); break;
      case LayerKind::kL2Normalize: l2_normalize_f32(in.elements(), layer.eps, x, y); break;
    }
  }
  for (std::size_t i = 0; i < outputs_.size(); ++i)
    hwc_to_planar(tensors_[outputs_[i]], arena + tensor_offsets_[outputs_[i]], output_buffers_[i].data());
  return std::span<const float>(output_buffers_[0]);
}

}  // namespace sparseface::nn
