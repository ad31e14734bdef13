#include "nn/int8_network.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "nn/arena_plan.h"
#include "nn/model_file.h"
#include "nn/quantize.h"

namespace sparseface::nn {
namespace {

Error invalid(const std::string& what) { return Error{ErrorCode::kInvalidArgument, "int8 network: " + what}; }

std::uint8_t quantize_value(float x, const TensorQuant& q) {
  return quantize_u8_value(x, 1.0f / q.scale, static_cast<float>(q.zero_point), static_cast<std::uint8_t>(q.max_code));
}

// SPARSEFACE_NN_<name>=7|8 into *bits when *bits is 0 and the variable is set.
Status bits_from_environment(const char* variable, int* bits) {
  if (*bits != 0) return ok_status();
  const char* value = std::getenv(variable);
  if (value == nullptr || *value == '\0') return ok_status();
  if (std::strcmp(value, "7") != 0 && std::strcmp(value, "8") != 0)
    return invalid(std::string(variable) + "=" + value + ": must be 7 or 8");
  *bits = value[0] - '0';
  return ok_status();
}

float dequantize_value(std::uint8_t v, const TensorQuant& q) {
  return q.scale * static_cast<float>(static_cast<std::int32_t>(v) - q.zero_point);
}

ConvShape conv_shape(const Layer& layer, const TensorShape& in, const TensorShape& out) {
  const Window& w = layer.window;
  ConvShape s;
  s.in_h = static_cast<int>(in.h);
  s.in_w = static_cast<int>(in.w);
  s.in_c = static_cast<int>(in.c);
  s.out_c = static_cast<int>(out.c);
  s.kernel_h = static_cast<int>(w.kernel_h);
  s.kernel_w = static_cast<int>(w.kernel_w);
  s.stride_h = static_cast<int>(w.stride_h);
  s.stride_w = static_cast<int>(w.stride_w);
  s.pad_top = static_cast<int>(w.pad_top);
  s.pad_left = static_cast<int>(w.pad_left);
  s.pad_bottom = static_cast<int>(w.pad_bottom);
  s.pad_right = static_cast<int>(w.pad_right);
  s.dilation_h = static_cast<int>(w.dilation_h);
  s.dilation_w = static_cast<int>(w.dilation_w);
  return s;
}

// Per layer, the residual add fused into it (fuse_residual_add): for a
// convolution whose output is read by exactly one layer, an add, and by no
// network output, whose other input is a different tensor already computed
// when the convolution runs (the network input, or a tensor an earlier
// layer writes), the add's index; -1 elsewhere.
std::vector<std::ptrdiff_t> residual_adds(const Model& model) {
  const std::size_t n = model.layers.size();
  std::vector<std::ptrdiff_t> fused(n, -1);
  std::vector<std::size_t> writer(model.tensors.size(), 0);  // the input (tensor 0): before layer 0
  std::vector<int> readers(model.tensors.size(), 0);
  std::vector<std::ptrdiff_t> reader(model.tensors.size(), -1);
  for (std::size_t i = 0; i < n; ++i) {
    writer[model.layers[i].output] = i;
    for (std::uint32_t t : model.layers[i].inputs) {
      ++readers[t];
      reader[t] = std::ptrdiff_t(i);
    }
  }
  for (std::uint32_t t : model.outputs) readers[t] += 2;
  for (std::size_t i = 0; i < n; ++i) {
    const Layer& conv = model.layers[i];
    if (conv.kind != LayerKind::kConv2d || runs_in_float(model, conv) || readers[conv.output] != 1) continue;
    const std::size_t j = std::size_t(reader[conv.output]);
    const Layer& add = model.layers[j];
    if (add.kind != LayerKind::kAdd || add.inputs.size() != 2 || add.inputs[0] == add.inputs[1]) continue;
    const std::uint32_t skip = add.inputs[0] == conv.output ? add.inputs[1] : add.inputs[0];
    const bool ready = skip == 0 || writer[skip] < i;
    if (ready && model.tensors[skip].elements() == model.tensors[conv.output].elements()) fused[i] = std::ptrdiff_t(j);
  }
  return fused;
}

}  // namespace

std::vector<std::int8_t> quantize_weights(std::span<const float> weights, std::span<const float> scales) {
  std::vector<std::int8_t> q(weights.size());
  const std::size_t per_channel = scales.empty() ? 0 : weights.size() / scales.size();
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double v = std::round(double{weights[i]} / double{scales[i / per_channel]});
    q[i] = static_cast<std::int8_t>(std::clamp(v, -127.0, 127.0));
  }
  return q;
}

Result<std::vector<std::int32_t>> quantize_bias(std::span<const float> bias, double input_scale,
                                                std::span<const float> weight_scales) {
  std::vector<std::int32_t> q(bias.size());
  for (std::size_t o = 0; o < bias.size(); ++o) {
    const double v = std::round(double{bias[o]} / (input_scale * double{weight_scales[o]}));
    if (!(std::abs(v) <= double{std::numeric_limits<std::int32_t>::max()}))
      return Error{ErrorCode::kOutOfRange, "bias " + std::to_string(o) + " does not fit int32 at its scale"};
    q[o] = static_cast<std::int32_t>(v);
  }
  return q;
}

bool runs_in_float(const Model& model, const Layer& layer) {
  return layer.kind == LayerKind::kFullyConnected &&
         std::find(model.outputs.begin(), model.outputs.end(), layer.output) != model.outputs.end();
}

int int8_weight_max(const Model& model, std::size_t i) {
  const Layer& layer = model.layers[i];
  if (!model.quant || layer.weight_count == 0 || runs_in_float(model, layer) || model.quant->weight_scales[i].empty())
    return 0;
  return max_abs_weight(quantize_weights(std::span(model.weights).subspan(layer.weight_offset, layer.weight_count),
                                         model.quant->weight_scales[i]));
}

TensorQuant activation_quant_7bit(const TensorQuant& q8) {
  TensorQuant q7;
  q7.scale = static_cast<float>(double{q8.scale} * 255.0 / 127.0);
  q7.zero_point = static_cast<std::int32_t>(std::lround(q8.zero_point * 127.0 / 255.0));
  q7.max_code = 127;
  return q7;
}

std::vector<TensorQuant> activation_params(const Model& model, int activation_bits) {
  if (!model.quant) return {};
  std::vector<TensorQuant> quant = model.quant->tensors;
  if (activation_bits != 7) return quant;
  std::vector<bool> seven(model.tensors.size(), false);
  for (const Layer& layer : model.layers) {
    if (layer.kind == LayerKind::kConv2d) seven[layer.inputs[0]] = true;
  }
  // A max pool's or flatten's input shares its output's parameters; from the
  // last layer back, so that a chain of them resolves.
  for (auto layer = model.layers.rbegin(); layer != model.layers.rend(); ++layer) {
    if ((layer->kind == LayerKind::kMaxPool || layer->kind == LayerKind::kFlatten) && seven[layer->output])
      seven[layer->inputs[0]] = true;
  }
  for (std::size_t t = 0; t < quant.size(); ++t) {
    if (seven[t] && quant[t].max_code == 255) quant[t] = activation_quant_7bit(quant[t]);
  }
  // Layers run in order, so an input's parameters are final before its output copies them.
  for (const Layer& layer : model.layers) {
    if (layer.kind == LayerKind::kMaxPool || layer.kind == LayerKind::kFlatten)
      quant[layer.output] = quant[layer.inputs[0]];
  }
  return quant;
}

Result<Int8Network> Int8Network::create(const Model& model, NetworkOptions options) {
  Result<Isa> isa = isa_from_environment();
  if (!isa) return isa.error();
  if (Status s = bits_from_environment("SPARSEFACE_NN_WEIGHT_BITS", &options.weight_bits); !s) return s.error();
  if (Status s = bits_from_environment("SPARSEFACE_NN_ACTIVATION_BITS", &options.activation_bits); !s) return s.error();
  return create(model, *isa, options);
}

Result<Int8Network> Int8Network::open(const std::filesystem::path& path, NetworkOptions options) {
  Result<Model> model = read_model(path);
  if (!model) return model.error();
  return create(*model, options);
}

Result<Int8Network> Int8Network::create(const Model& model, Isa isa, NetworkOptions options) {
  if (Status s = validate_model(model); !s) return invalid(s.error().message);
  if (!model.quant) return invalid("the model has no int8 section (run sparseface nn quantize)");
  if (!isa_available(isa)) return invalid(std::string("kernel path ") + to_string(isa) + " is not available here");
  QuantParams qp = *model.quant;
  if (options.weight_bits != 0) {
    Result<std::vector<std::vector<float>>> scales = weight_scales(model, options.weight_bits);
    if (!scales) return invalid(scales.error().message);
    qp.weight_scales = std::move(scales).value();
  }
  if (options.activation_bits != 0 && options.activation_bits != 7 && options.activation_bits != 8)
    return invalid("activation bits must be 7 or 8, not " + std::to_string(options.activation_bits));
  qp.tensors = activation_params(model, options.activation_bits);
  Int8Network net;
  net.isa_ = isa;
  net.tensors_ = model.tensors;
  net.layers_ = model.layers;
  net.quant_ = qp.tensors;
  net.outputs_ = model.outputs;
  std::vector<std::size_t> bytes;
  for (const TensorShape& t : model.tensors) bytes.push_back(t.elements());
  // The residual adds fused into their convolutions, decided once here: the
  // add's output is written during the convolution's step, so it lives from
  // there (apart from the convolution's input and the skip tensor).
  std::vector<std::ptrdiff_t> fused_add(model.layers.size(), -1);
  if (options.fuse_residual_add) fused_add = residual_adds(model);
  std::vector<std::size_t> written_at(model.tensors.size(), kNotEarlier);
  net.written_.assign(model.tensors.size(), true);
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    if (fused_add[i] < 0) continue;
    written_at[model.layers[std::size_t(fused_add[i])].output] = i;
    net.written_[model.layers[i].output] = false;
    ++net.fused_adds_;
  }
  const ArenaPlan plan = plan_arena(model, bytes, !options.keep_every_tensor, written_at);
  net.offsets_ = plan.offsets;
  net.arena_.assign(plan.bytes, 0);
  net.float_results_.resize(model.tensors.size());

  // An add layer's parameters, its output clamped to the tensor's codes.
  auto add_params = [&](const Layer& layer) -> Result<AddParams> {
    const TensorQuant& qa = qp.tensors[layer.inputs[0]];
    const TensorQuant& qb = qp.tensors[layer.inputs[1]];
    const TensorQuant& qout = qp.tensors[layer.output];
    Result<AddParams> p =
        make_add_params(qa.scale, qa.zero_point, qb.scale, qb.zero_point, qout.scale, qout.zero_point, layer.relu);
    if (p) p->output_max = std::min(p->output_max, qout.max_code);
    return p;
  };
  std::size_t scratch = 0;
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    const Layer& layer = model.layers[i];
    const std::string where = "layer " + std::to_string(i) + " (" + to_string(layer.kind) + "): ";
    const TensorShape& in = model.tensors[layer.inputs[0]];
    const TensorShape& out = model.tensors[layer.output];
    const TensorQuant& qin = qp.tensors[layer.inputs[0]];
    const TensorQuant& qout = qp.tensors[layer.output];
    Step step{layer.kind, net.offsets_[layer.inputs[0]], layer.inputs.size() > 1 ? net.offsets_[layer.inputs[1]] : 0,
              net.offsets_[layer.output], 0};
    if (runs_in_float(model, layer)) {
      FloatHead head;
      const auto w = std::span(model.weights).subspan(layer.weight_offset, layer.weight_count);
      const auto b = std::span(model.weights).subspan(layer.bias_offset, layer.bias_count);
      head.weights.assign(w.begin(), w.end());
      head.bias.assign(b.begin(), b.end());
      if (head.weights.size() != std::size_t{out.c} * in.elements() || head.bias.size() != out.c)
        return invalid(where + "weights do not match the layer's shape");
      step.float_head = true;
      step.index = net.float_heads_.size();
      net.float_heads_.push_back(std::move(head));
      net.float_results_[layer.output].assign(out.elements(), 0.0f);
      net.steps_.push_back(step);
      continue;
    }
    switch (layer.kind) {
      case LayerKind::kConv2d:
      case LayerKind::kFullyConnected: {
        const std::span<const float> scales = qp.weight_scales[i];
        const std::vector<std::int8_t> w =
            quantize_weights(std::span(model.weights).subspan(layer.weight_offset, layer.weight_count), scales);
        Result<std::vector<std::int32_t>> b =
            quantize_bias(std::span(model.weights).subspan(layer.bias_offset, layer.bias_count), qin.scale, scales);
        if (!b) return invalid(where + b.error().message);
        Result<Requant> rq = make_requant(qin.scale, scales, qout.scale, qout.zero_point, layer.relu);
        if (!rq) return invalid(where + rq.error().message);
        rq->output_max = std::min(rq->output_max, qout.max_code);
        Result<PackedConv> packed =
            pack_conv(isa, conv_shape(layer, in, out), w, *b, qin.zero_point, *rq, qin.max_code);
        if (!packed) return invalid(where + packed.error().message);
        scratch = std::max(scratch, packed->scratch_bytes());
        if (fused_add[i] >= 0) {
          const Layer& add = model.layers[std::size_t(fused_add[i])];
          Result<AddParams> p = add_params(add);
          if (!p) return invalid("layer " + std::to_string(fused_add[i]) + " (add): " + p.error().message);
          // The convolution's output is input a of conv_add_u8.
          const bool conv_is_a = add.inputs[0] == layer.output;
          step.fused_add = true;
          step.in1 = net.offsets_[conv_is_a ? add.inputs[1] : add.inputs[0]];
          step.out = net.offsets_[add.output];
          step.add_index = net.adds_.size();
          net.adds_.push_back(conv_is_a ? *p : swap_add_inputs(*p));
        }
        step.index = net.convs_.size();
        net.convs_.push_back(std::move(packed).value());
        break;
      }
      case LayerKind::kAdd: {
        Result<AddParams> p = add_params(layer);
        if (!p) return invalid(where + p.error().message);
        step.fused_away = std::find(fused_add.begin(), fused_add.end(), std::ptrdiff_t(i)) != fused_add.end();
        step.index = net.adds_.size();
        net.adds_.push_back(*p);
        break;
      }
      case LayerKind::kMaxPool: {
        // Max pooling is exact only when the output keeps the input's scale.
        if (qin != qout) return invalid(where + "output quantisation must equal its input's");
        const Window& w = layer.window;
        PoolShape s{static_cast<int>(in.h),         static_cast<int>(in.w),       static_cast<int>(in.c),
                    static_cast<int>(w.kernel_h),   static_cast<int>(w.kernel_w), static_cast<int>(w.stride_h),
                    static_cast<int>(w.stride_w),   static_cast<int>(w.pad_top),  static_cast<int>(w.pad_left),
                    static_cast<int>(w.pad_bottom), static_cast<int>(w.pad_right)};
        if (Status st = check_pool_shape(s); !st) return invalid(where + st.error().message);
        step.index = net.pools_.size();
        net.pools_.push_back(s);
        break;
      }
      case LayerKind::kGlobalAvgPool: {
        Result<AvgPoolParams> p = make_global_avgpool_params(static_cast<int>(in.h * in.w), static_cast<int>(in.c),
                                                             qin.scale, qin.zero_point, qout.scale, qout.zero_point);
        if (!p) return invalid(where + p.error().message);
        p->output_max = std::min(p->output_max, qout.max_code);
        step.index = net.avgpools_.size();
        net.avgpools_.push_back(*p);
        break;
      }
      case LayerKind::kFlatten:
        if (qin != qout) return invalid(where + "output quantisation must equal its input's");
        break;
      case LayerKind::kL2Normalize:
        step.index = i;
        net.float_results_[layer.output].assign(out.elements(), 0.0f);
        break;
      case LayerKind::kAvgPool: return invalid(where + "no int8 kernel for windowed average pooling");
    }
    net.steps_.push_back(step);
  }
  net.scratch_.assign(std::max<std::size_t>(scratch, 1), std::byte{0});
  net.input_planar_.assign(model.tensors[0].elements(), 0);
  for (std::uint32_t t : model.outputs) net.output_buffers_.emplace_back(model.tensors[t].elements(), 0.0f);
  return net;
}

std::span<const std::uint8_t> Int8Network::tensor(std::size_t t) const {
  return std::span(arena_).subspan(offsets_[t], tensors_[t].elements());
}

void Int8Network::set_tensor(std::size_t t, std::span<const float> hwc) {
  std::uint8_t* dst = arena_.data() + offsets_[t];
  const float inverse_scale = 1.0f / quant_[t].scale, zero_point = static_cast<float>(quant_[t].zero_point);
  quantize_u8(isa_, inverse_scale, zero_point, hwc.data(), dst, hwc.size(),
              static_cast<std::uint8_t>(quant_[t].max_code));
}

void Int8Network::dequantize_tensor(std::size_t t, std::span<float> hwc) const {
  if (!float_results_[t].empty()) {
    std::copy(float_results_[t].begin(), float_results_[t].end(), hwc.begin());
    return;
  }
  const std::uint8_t* src = arena_.data() + offsets_[t];
  for (std::size_t i = 0; i < hwc.size(); ++i) hwc[i] = dequantize_value(src[i], quant_[t]);
}

void Int8Network::run_layer(std::size_t i) {
  const Step& step = steps_[i];
  std::uint8_t* arena = arena_.data();
  const std::uint8_t* x = arena + step.in0;
  std::uint8_t* y = arena + step.out;
  const Layer& layer = layers_[i];
  if (step.float_head) {
    const FloatHead& head = float_heads_[step.index];
    const TensorQuant& qin = quant_[layer.inputs[0]];
    const std::size_t n = tensors_[layer.inputs[0]].elements();
    std::vector<float>& f = float_results_[layer.output];
    for (std::size_t o = 0; o < f.size(); ++o) {
      float acc = head.bias[o];
      const float* w = head.weights.data() + o * n;
      for (std::size_t k = 0; k < n; ++k) acc += w[k] * dequantize_value(x[k], qin);
      f[o] = layer.relu ? std::max(acc, 0.0f) : acc;
      y[o] = quantize_value(f[o], quant_[layer.output]);
    }
    return;
  }
  switch (step.kind) {
    case LayerKind::kConv2d:
    case LayerKind::kFullyConnected:
      if (step.fused_add)
        conv_add_u8(convs_[step.index], adds_[step.add_index], x, arena + step.in1, y, scratch_.data());
      else
        conv_u8(convs_[step.index], x, y, scratch_.data());
      break;
    case LayerKind::kAdd:
      // A fused add's output is its convolution's (that step wrote it).
      if (!step.fused_away) add_u8(isa_, adds_[step.index], x, arena + step.in1, y, tensors_[layer.output].elements());
      break;
    case LayerKind::kMaxPool: maxpool_u8(isa_, pools_[step.index], x, y); break;
    case LayerKind::kGlobalAvgPool: global_avgpool_u8(isa_, avgpools_[step.index], x, y); break;
    case LayerKind::kFlatten: std::memcpy(y, x, tensors_[layer.output].elements()); break;
    case LayerKind::kL2Normalize: {
      // In float from the dequantised input: an embedding's direction is
      // what matters, and uint8 would cost it precision for nothing.
      const TensorQuant& qin = quant_[layer.inputs[0]];
      std::vector<float>& f = float_results_[layer.output];
      double sum = 0.0;
      for (std::size_t k = 0; k < f.size(); ++k) {
        f[k] = dequantize_value(x[k], qin);
        sum += double{f[k]} * double{f[k]};
      }
      const float norm = std::max(static_cast<float>(std::sqrt(sum)), layer.eps);
      for (std::size_t k = 0; k < f.size(); ++k) {
        f[k] /= norm;
        y[k] = quantize_value(f[k], quant_[layer.output]);
      }
      break;
    }
    case LayerKind::kAvgPool: break;  // refused at load
  }
}

Result<std::span<const float>> Int8Network::run(std::span<const float> input) {
  const TensorShape& s = tensors_[0];
  if (input.size() != s.elements())
    return Error{ErrorCode::kInvalidArgument, "network input has " + std::to_string(input.size()) +
                                                  " values, the model takes " + std::to_string(s.elements())};
  // Planar float -> planar uint8 (contiguous, vectorised) -> H x W x C.
  const std::size_t pixels = std::size_t{s.h} * s.w;
  const float inverse_scale = 1.0f / quant_[0].scale, zero_point = static_cast<float>(quant_[0].zero_point);
  std::uint8_t* planar = input_planar_.data();
  quantize_u8(isa_, inverse_scale, zero_point, input.data(), planar, input.size(),
              static_cast<std::uint8_t>(quant_[0].max_code));
  std::uint8_t* in = arena_.data() + offsets_[0];
  interleave_u8(isa_, planar, pixels, s.c, in);
  for (std::size_t i = 0; i < steps_.size(); ++i) run_layer(i);
  for (std::size_t o = 0; o < outputs_.size(); ++o) {
    const std::uint32_t t = outputs_[o];
    const TensorShape& os = tensors_[t];
    const std::size_t op = std::size_t{os.h} * os.w;
    std::vector<float>& dst = output_buffers_[o];
    const std::uint8_t* q = arena_.data() + offsets_[t];
    for (std::size_t c = 0; c < os.c; ++c)
      for (std::size_t p = 0; p < op; ++p)
        dst[c * op + p] =
            float_results_[t].empty() ? dequantize_value(q[p * os.c + c], quant_[t]) : float_results_[t][p * os.c + c];
  }
  return std::span<const float>(output_buffers_[0]);
}

}  // namespace sparseface::nn
