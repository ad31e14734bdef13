#include "baselines/onednn/onednn_network.h"

#include <oneapi/dnnl/dnnl.hpp>

#include <algorithm>
#include <cstring>
#include <limits>
#include <optional>
#include <unordered_map>

#include "baselines/onednn/onednn_threads.h"
#include "nn/arena_plan.h"
#include "nn/int8_network.h"
#include "common/aligned_buffer.h"

namespace sparseface {
namespace {

using dnnl::memory;
using dt = memory::data_type;
using tag = memory::format_tag;

Error invalid(const std::string& what) { return Error{ErrorCode::kInvalidArgument, "oneDNN network: " + what}; }

memory::dims dims_of(const nn::TensorShape& s) {
  return {1, static_cast<memory::dim>(s.c), static_cast<memory::dim>(s.h), static_cast<memory::dim>(s.w)};
}

memory::dims pair(std::uint32_t a, std::uint32_t b) {
  return {static_cast<memory::dim>(a), static_cast<memory::dim>(b)};
}

// Float tensors (a float head's or an L2 normalisation's output, C x 1 x 1)
// are plain N C H W f32 everywhere.
memory::desc float_md(const nn::TensorShape& s) { return memory::desc(dims_of(s), dt::f32, tag::nchw); }

// User-managed scratchpads, so that one buffer made at load serves every
// primitive (oneDNN would otherwise manage its own).
dnnl::primitive_attr base_attr() {
  dnnl::primitive_attr attr;
  attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  return attr;
}

bool is_reference(const std::string& implementation) { return implementation.rfind("ref", 0) == 0; }

// One model tensor as oneDNN holds it.
struct Value {
  bool defined = false;
  bool is_float = false;  // f32 (planar), else u8 with the tensor's scale and zero point
  memory::desc md;        // the layout its producer chose
  // The tensor whose arena bytes hold it: itself, the residual it was summed
  // into, or flatten's input.
  std::uint32_t storage = 0;
  float* external = nullptr;  // a float network output is written straight into its output buffer
};

// A tensor argument in the arena, bound to its bytes once the arena is planned.
struct TensorArg {
  int arg = 0;
  memory::desc md;
  std::uint32_t storage = 0;
};

struct Step {
  dnnl::primitive primitive;
  std::unordered_map<int, memory> args;  // weights, bias and private buffers at build; arena tensors at binding
  std::vector<TensorArg> tensors;
  memory::desc scratchpad;
  OnednnStep info;
};

// A residual add carried out by the convolution producing one of its inputs.
struct Fusion {
  std::size_t add = 0;         // the add layer
  std::uint32_t residual = 0;  // its other input, which the convolution overwrites
};

class Executor {
 public:
  Status build(const nn::Model& model, const OnednnOptions& options);
  Status bind();
  Result<std::span<const float>> run(std::span<const float> input);
  void run_step(std::size_t i);

  std::vector<nn::TensorShape> shapes;
  std::vector<std::uint32_t> outputs;
  std::vector<std::vector<float>> output_buffers;
  std::vector<OnednnStep> infos;
  std::size_t arena_bytes = 0;

 private:
  Status conv(std::size_t i);
  Result<Step> make_conv(std::size_t i, const Fusion* fusion, memory::desc& src_chosen, memory::desc& dst_chosen);
  Status add(std::size_t i);
  Status pool(std::size_t i);
  Status global_pool(std::size_t i);
  Status flatten(std::size_t i);
  Status float_head(std::size_t i);
  Status l2_normalize(std::size_t i);
  Status input_and_outputs();
  std::optional<Fusion> residual_for(std::size_t j) const;

  // The u8 md to read tensor t with; tensor 0 is undefined until its first
  // reader: a convolution may choose its layout (`any`), others get NHWC.
  Result<memory::desc> int8_input(std::uint32_t t, bool any_ok, const std::string& where);
  memory dequantised(std::uint32_t t, Step& step);
  void use(Step& step, int arg, const memory::desc& md, std::uint32_t t);
  void define(std::uint32_t t, bool is_float, const memory::desc& md);
  float* external_for(std::uint32_t t);
  bool is_output(std::uint32_t t) const;
  void push(Step step, const std::string& primitive, const dnnl::primitive_desc_base& pd,
            std::vector<std::size_t> layers);
  void run_once(std::span<Step> some);

  const nn::Model* model_ = nullptr;  // during build only
  OnednnOptions options_;
  std::vector<nn::TensorQuant> quant_;
  std::vector<std::vector<std::size_t>> readers_;
  std::vector<bool> done_;
  std::vector<nn::Layer> layers_;
  std::vector<Value> values_;
  std::vector<Step> steps_;

  dnnl::engine engine_{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream_{engine_};
  memory input_;  // f32 planar over the caller's input; its handle is set per run
  AlignedBuffer<std::uint8_t> arena_, scratchpad_;
};

bool Executor::is_output(std::uint32_t t) const {
  return std::find(outputs.begin(), outputs.end(), t) != outputs.end();
}

float* Executor::external_for(std::uint32_t t) {
  for (std::size_t o = 0; o < outputs.size(); ++o)
    if (outputs[o] == t) return output_buffers[o].data();
  return nullptr;
}

void Executor::define(std::uint32_t t, bool is_float, const memory::desc& md) {
  Value& v = values_[t];
  v.defined = true;
  v.is_float = is_float;
  v.md = md;
  v.storage = t;
  v.external = is_float ? external_for(t) : nullptr;
}

void Executor::use(Step& step, int arg, const memory::desc& md, std::uint32_t t) {
  const Value& v = values_[t];
  if (v.external != nullptr)
    step.args[arg] = memory(md, engine_, v.external);
  else
    step.tensors.push_back({arg, md, v.storage});
}

void Executor::push(Step step, const std::string& primitive, const dnnl::primitive_desc_base& pd,
                    std::vector<std::size_t> layers) {
  step.scratchpad = pd.scratchpad_desc();
  step.info = {std::move(layers), primitive, pd.impl_info_str()};
  steps_.push_back(std::move(step));
}

Result<memory::desc> Executor::int8_input(std::uint32_t t, bool any_ok, const std::string& where) {
  const Value& v = values_[t];
  if (v.defined && v.is_float)
    return invalid(where + "reads a float tensor (only L2 normalisation reads float results here)");
  if (v.defined) return v.md;
  if (any_ok) return memory::desc(dims_of(shapes[t]), dt::u8, tag::any);
  define(t, false, memory::desc(dims_of(shapes[t]), dt::u8, tag::nhwc));
  return values_[t].md;
}

// A float copy of u8 tensor t (real = scale * (q - zero_point)), made by a
// reorder step of its own into a private buffer.
memory Executor::dequantised(std::uint32_t t, Step& reorder_step) {
  const nn::TensorQuant& q = quant_[t];
  const memory::desc dst_md = float_md(shapes[t]);
  dnnl::primitive_attr attr = base_attr();
  attr.set_output_scales(0, {q.scale});
  if (q.zero_point != 0) attr.set_zero_points(DNNL_ARG_SRC, 0, {q.zero_point});
  const dnnl::reorder::primitive_desc pd(engine_, values_[t].md, engine_, dst_md, attr);
  memory dst(dst_md, engine_);
  reorder_step.primitive = dnnl::reorder(pd);
  use(reorder_step, DNNL_ARG_SRC, values_[t].md, t);
  reorder_step.args[DNNL_ARG_DST] = dst;
  reorder_step.scratchpad = pd.scratchpad_desc();
  reorder_step.info.primitive = "reorder (dequantise)";
  reorder_step.info.implementation = pd.impl_info_str();
  return dst;
}

// Layer j's convolution can carry the residual add that alone reads its
// output when the add's other input already exists and nothing reads its
// bytes after j: the convolution then writes the add's result over it.
std::optional<Fusion> Executor::residual_for(std::size_t j) const {
  const nn::Layer& conv = model_->layers[j];
  if (!options_.fuse_residual_add || conv.kind != nn::LayerKind::kConv2d || conv.relu) return std::nullopt;
  const std::uint32_t a = conv.output;
  if (readers_[a].size() != 1 || is_output(a)) return std::nullopt;
  const std::size_t i = readers_[a][0];
  const nn::Layer& add = model_->layers[i];
  if (add.kind != nn::LayerKind::kAdd || add.inputs[0] == add.inputs[1]) return std::nullopt;
  const std::uint32_t b = add.inputs[0] == a ? add.inputs[1] : add.inputs[0];
  const Value& vb = values_[b];
  if (!vb.defined || vb.is_float || vb.external != nullptr) return std::nullopt;
  const Value& vx = values_[conv.inputs[0]];
  if (vx.defined && !vx.is_float && vx.storage == vb.storage) return std::nullopt;  // in place over its own input
  for (std::uint32_t t = 0; t < values_.size(); ++t) {
    const Value& v = values_[t];
    if (!v.defined || v.is_float || v.storage != vb.storage) continue;
    if (is_output(t)) return std::nullopt;
    for (std::size_t r : readers_[t])
      if (r > j && !(t == b && r == i)) return std::nullopt;
  }
  return Fusion{i, b};
}

Result<Step> Executor::make_conv(std::size_t i, const Fusion* fusion, memory::desc& src_chosen,
                                 memory::desc& dst_chosen) {
  const nn::Model& model = *model_;
  const nn::Layer& layer = model.layers[i];
  const std::string where = "layer " + std::to_string(i) + " (" + nn::to_string(layer.kind) + "): ";
  const std::uint32_t x = layer.inputs[0];
  const nn::TensorShape& in = shapes[x];
  const nn::TensorShape& out = shapes[layer.output];
  const nn::TensorQuant& qin = quant_[x];
  // Fused, the convolution's result is the add's output, at the add's scale.
  const std::uint32_t result = fusion != nullptr ? model.layers[fusion->add].output : layer.output;
  const nn::TensorQuant& qout = quant_[result];
  const bool relu = fusion != nullptr ? model.layers[fusion->add].relu : layer.relu;

  // The int8 weights and biases our runtime packs, value for value.
  const std::span<const float> scales = model.quant->weight_scales[i];
  std::vector<std::int8_t> w =
      nn::quantize_weights(std::span(model.weights).subspan(layer.weight_offset, layer.weight_count), scales);
  Result<std::vector<std::int32_t>> bias =
      nn::quantize_bias(std::span(model.weights).subspan(layer.bias_offset, layer.bias_count), qin.scale, scales);
  if (!bias) return invalid(where + bias.error().message);

  Result<memory::desc> src = int8_input(x, true, where);
  if (!src) return src.error();
  const nn::Window& win = layer.window;
  const memory::dims wei_dims{static_cast<memory::dim>(out.c), static_cast<memory::dim>(in.c),
                              static_cast<memory::dim>(win.kernel_h), static_cast<memory::dim>(win.kernel_w)};
  const memory::dims bias_dims{static_cast<memory::dim>(out.c)};
  const memory::desc dst =
      fusion != nullptr ? values_[fusion->residual].md : memory::desc(dims_of(out), dt::u8, tag::any);
  // oneDNN counts dilation from 0 (1 = one gap), nn::Window from 1.
  const dnnl::convolution_forward::desc desc(
      dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct, *src,
      memory::desc(wei_dims, dt::s8, tag::any), memory::desc(bias_dims, dt::s32, tag::x), dst,
      pair(win.stride_h, win.stride_w), pair(win.dilation_h - 1, win.dilation_w - 1), pair(win.pad_top, win.pad_left),
      pair(win.pad_bottom, win.pad_right));

  dnnl::primitive_attr attr = base_attr();
  // oneDNN 2.x adds an s32 bias to the accumulator before the output scale,
  // so the bias at scale in_scale * w_scale[o] is ours unchanged.
  std::vector<float> out_scales(out.c);
  for (std::size_t c = 0; c < out.c; ++c)
    out_scales[c] = static_cast<float>(double{qin.scale} * double{scales[c]} / double{qout.scale});
  attr.set_output_scales(1 << 1, out_scales);
  if (qin.zero_point != 0) attr.set_zero_points(DNNL_ARG_SRC, 0, {qin.zero_point});
  if (qout.zero_point != 0) attr.set_zero_points(DNNL_ARG_DST, 0, {qout.zero_point});
  // Post-ops act on the real value in output units, before the destination
  // zero point is added: the residual's (q - zp) * s_b / s_out, then ReLU.
  dnnl::post_ops ops;
  if (fusion != nullptr) {
    const nn::TensorQuant& qb = quant_[fusion->residual];
    const auto sum_scale = static_cast<float>(double{qb.scale} / double{qout.scale});
    if (qb.zero_point != 0)
      ops.append_sum(sum_scale, qb.zero_point);
    else
      ops.append_sum(sum_scale);
  }
  if (relu) ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
  attr.set_post_ops(ops);
  const dnnl::convolution_forward::primitive_desc pd(desc, attr, engine_);

  Step step;
  step.primitive = dnnl::convolution_forward(pd);
  memory user_w({wei_dims, dt::s8, tag::ohwi}, engine_, w.data());
  memory packed_w(pd.weights_desc(), engine_);
  dnnl::reorder(user_w, packed_w).execute(stream_, user_w, packed_w);
  stream_.wait();
  memory b(pd.bias_desc(), engine_);
  std::memcpy(b.get_data_handle(), bias->data(), bias->size() * sizeof(std::int32_t));
  step.args[DNNL_ARG_WEIGHTS] = packed_w;
  step.args[DNNL_ARG_BIAS] = b;
  step.scratchpad = pd.scratchpad_desc();
  step.info = {fusion != nullptr ? std::vector<std::size_t>{i, fusion->add} : std::vector<std::size_t>{i},
               fusion != nullptr ? "convolution+sum" : "convolution", pd.impl_info_str()};
  src_chosen = pd.src_desc();
  dst_chosen = pd.dst_desc();
  return step;
}

Status Executor::conv(std::size_t i) {
  const nn::Layer& layer = model_->layers[i];
  const std::uint32_t x = layer.inputs[0];
  memory::desc src, dst;
  std::optional<Step> chosen;
  std::optional<Fusion> fusion = residual_for(i);
  if (fusion) {
    // Fall back to the plain convolution (and a binary add later) where
    // oneDNN cannot fuse, or would fuse only in its reference kernel.
    try {
      Result<Step> fused = make_conv(i, &*fusion, src, dst);
      if (!fused) return fused.error();
      if (!is_reference(fused->info.implementation)) chosen = std::move(fused).value();
    } catch (const dnnl::error&) {
    }
  }
  if (!chosen) {
    fusion.reset();
    Result<Step> plain = make_conv(i, nullptr, src, dst);
    if (!plain) return plain.error();
    chosen = std::move(plain).value();
  }
  if (!values_[x].defined) define(x, false, src);
  use(*chosen, DNNL_ARG_SRC, src, x);
  if (fusion) {
    const std::uint32_t out = model_->layers[fusion->add].output;
    values_[out] = values_[fusion->residual];
    use(*chosen, DNNL_ARG_DST, dst, out);
    done_[fusion->add] = true;
  } else {
    define(layer.output, false, dst);
    use(*chosen, DNNL_ARG_DST, dst, layer.output);
  }
  steps_.push_back(std::move(*chosen));
  return ok_status();
}

Status Executor::add(std::size_t i) {
  const nn::Layer& layer = model_->layers[i];
  const std::string where = "layer " + std::to_string(i) + " (add): ";
  const std::uint32_t a = layer.inputs[0], b = layer.inputs[1];
  Result<memory::desc> ma = int8_input(a, false, where);
  if (!ma) return ma.error();
  Result<memory::desc> mb = int8_input(b, false, where);
  if (!mb) return mb.error();
  const nn::TensorQuant &qa = quant_[a], &qb = quant_[b], &qo = quant_[layer.output];
  // out = zp_o + (sa (qa - zp_a) + sb (qb - zp_b)) / so: binary's input
  // scales, then the zero points as one offset; ReLU keeps q >= zp_o.
  const double s0 = double{qa.scale} / double{qo.scale}, s1 = double{qb.scale} / double{qo.scale};
  dnnl::primitive_attr attr = base_attr();
  attr.set_scales(DNNL_ARG_SRC_0, 0, {static_cast<float>(s0)});
  attr.set_scales(DNNL_ARG_SRC_1, 0, {static_cast<float>(s1)});
  dnnl::post_ops ops;
  const double offset = qo.zero_point - s0 * qa.zero_point - s1 * qb.zero_point;
  ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_linear, 1.0f, static_cast<float>(offset));
  if (layer.relu) ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_clip, static_cast<float>(qo.zero_point), 255.0f);
  attr.set_post_ops(ops);
  const dnnl::binary::desc desc(dnnl::algorithm::binary_add, *ma, *mb,
                                memory::desc(dims_of(shapes[layer.output]), dt::u8, tag::any));
  const dnnl::binary::primitive_desc pd(desc, attr, engine_);
  Step step;
  step.primitive = dnnl::binary(pd);
  use(step, DNNL_ARG_SRC_0, *ma, a);
  use(step, DNNL_ARG_SRC_1, *mb, b);
  define(layer.output, false, pd.dst_desc());
  use(step, DNNL_ARG_DST, pd.dst_desc(), layer.output);
  push(std::move(step), "binary add", pd, {i});
  return ok_status();
}

Status Executor::pool(std::size_t i) {
  const nn::Layer& layer = model_->layers[i];
  const std::string where = "layer " + std::to_string(i) + " (max pool): ";
  const std::uint32_t x = layer.inputs[0];
  // As in our runtime: max pooling is exact only at its input's scale.
  if (quant_[x] != quant_[layer.output]) return invalid(where + "output quantisation must equal its input's");
  Result<memory::desc> src = int8_input(x, false, where);
  if (!src) return src.error();
  const nn::Window& w = layer.window;
  const dnnl::pooling_forward::desc desc(dnnl::prop_kind::forward_inference, dnnl::algorithm::pooling_max, *src,
                                         memory::desc(dims_of(shapes[layer.output]), dt::u8, tag::any),
                                         pair(w.stride_h, w.stride_w), pair(w.kernel_h, w.kernel_w),
                                         pair(w.pad_top, w.pad_left), pair(w.pad_bottom, w.pad_right));
  const dnnl::pooling_forward::primitive_desc pd(desc, base_attr(), engine_);
  Step step;
  step.primitive = dnnl::pooling_forward(pd);
  use(step, DNNL_ARG_SRC, *src, x);
  define(layer.output, false, pd.dst_desc());
  use(step, DNNL_ARG_DST, pd.dst_desc(), layer.output);
  push(std::move(step), "pooling max", pd, {i});
  return ok_status();
}

Status Executor::global_pool(std::size_t i) {
  const nn::Layer& layer = model_->layers[i];
  const std::string where = "layer " + std::to_string(i) + " (global avg pool): ";
  const std::uint32_t x = layer.inputs[0];
  Result<memory::desc> src = int8_input(x, false, where);
  if (!src) return src.error();
  const nn::TensorShape& in = shapes[x];
  const nn::TensorQuant &qi = quant_[x], &qo = quant_[layer.output];
  dnnl::primitive_attr attr = base_attr();
  // The mean m of the u8 values requantised: zp_o + (m - zp_i) * si / so.
  if (qi != qo) {
    const double ratio = double{qi.scale} / double{qo.scale};
    dnnl::post_ops ops;
    ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_linear, static_cast<float>(ratio),
                       static_cast<float>(qo.zero_point - ratio * qi.zero_point));
    attr.set_post_ops(ops);
  }
  const dnnl::pooling_forward::desc desc(dnnl::prop_kind::forward_inference,
                                         dnnl::algorithm::pooling_avg_exclude_padding, *src,
                                         memory::desc(dims_of(shapes[layer.output]), dt::u8, tag::any), pair(1, 1),
                                         pair(in.h, in.w), pair(0, 0), pair(0, 0));
  const dnnl::pooling_forward::primitive_desc pd(desc, attr, engine_);
  Step step;
  step.primitive = dnnl::pooling_forward(pd);
  use(step, DNNL_ARG_SRC, *src, x);
  define(layer.output, false, pd.dst_desc());
  use(step, DNNL_ARG_DST, pd.dst_desc(), layer.output);
  push(std::move(step), "pooling avg (global)", pd, {i});
  return ok_status();
}

Status Executor::flatten(std::size_t i) {
  const nn::Layer& layer = model_->layers[i];
  const std::string where = "layer " + std::to_string(i) + " (flatten): ";
  const std::uint32_t x = layer.inputs[0];
  if (quant_[x] != quant_[layer.output]) return invalid(where + "output quantisation must equal its input's");
  Result<memory::desc> src = int8_input(x, false, where);
  if (!src) return src.error();
  // C x 1 x 1 in, the same out: the output is the input's memory.
  values_[layer.output] = values_[x];
  return ok_status();
}

// A fully connected network output, in float on the dequantised input with
// the fp32 weights, as our runtime runs it (nn/int8_network.h).
Status Executor::float_head(std::size_t i) {
  const nn::Model& model = *model_;
  const nn::Layer& layer = model.layers[i];
  const std::string where = "layer " + std::to_string(i) + " (fully connected, float head): ";
  const std::uint32_t x = layer.inputs[0];
  Result<memory::desc> src = int8_input(x, false, where);
  if (!src) return src.error();
  const nn::TensorShape& in = shapes[x];
  const nn::TensorShape& out = shapes[layer.output];
  Step deq;
  const memory input = dequantised(x, deq);
  deq.info.layers = {i};
  steps_.push_back(std::move(deq));

  const memory::dims wei_dims{static_cast<memory::dim>(out.c), static_cast<memory::dim>(in.c),
                              static_cast<memory::dim>(in.h), static_cast<memory::dim>(in.w)};
  const memory::dims dst_dims{1, static_cast<memory::dim>(out.c)};
  const dnnl::inner_product_forward::desc desc(
      dnnl::prop_kind::forward_inference, float_md(in), memory::desc(wei_dims, dt::f32, tag::any),
      memory::desc({static_cast<memory::dim>(out.c)}, dt::f32, tag::x), memory::desc(dst_dims, dt::f32, tag::nc));
  dnnl::primitive_attr attr = base_attr();
  if (layer.relu) {
    dnnl::post_ops ops;
    ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
    attr.set_post_ops(ops);
  }
  const dnnl::inner_product_forward::primitive_desc pd(desc, attr, engine_);
  Step step;
  step.primitive = dnnl::inner_product_forward(pd);
  // O x C fp32 weights are O x C x 1 x 1, oihw.
  float* fp32_weights = const_cast<float*>(model.weights.data() + layer.weight_offset);  // read only
  memory user_w({wei_dims, dt::f32, tag::oihw}, engine_, fp32_weights);
  memory packed_w(pd.weights_desc(), engine_);
  dnnl::reorder(user_w, packed_w).execute(stream_, user_w, packed_w);
  stream_.wait();
  memory b(pd.bias_desc(), engine_);
  std::memcpy(b.get_data_handle(), model.weights.data() + layer.bias_offset, out.c * sizeof(float));
  step.args[DNNL_ARG_SRC] = input;
  step.args[DNNL_ARG_WEIGHTS] = packed_w;
  step.args[DNNL_ARG_BIAS] = b;
  define(layer.output, true, float_md(out));
  use(step, DNNL_ARG_DST, pd.dst_desc(), layer.output);
  push(std::move(step), "inner product f32", pd, {i});
  return ok_status();
}

// x / max(||x||, eps) in float, as F.normalize and our runtime. oneDNN
// 2.6's lp-norm reductions have reference kernels only (slow: bench/README.md,
// "Against oneDNN called directly"), so the norm is a sum of squares on its
// jit kernels: x * x (binary), summed over 1 x C (reduction) with sqrt and
// max(., eps) as post-ops, then x / norm (binary). All on flat 1 x C views.
Status Executor::l2_normalize(std::size_t i) {
  const nn::Layer& layer = model_->layers[i];
  const std::uint32_t x = layer.inputs[0];
  const memory::desc flat({1, static_cast<memory::dim>(shapes[x].c)}, dt::f32, tag::nc);
  const memory::desc scalar({1, 1}, dt::f32, tag::nc);
  memory input;
  const bool float_input = values_[x].defined && values_[x].is_float;
  if (!float_input) {
    Result<memory::desc> src = int8_input(x, false, "layer " + std::to_string(i) + " (L2 normalise): ");
    if (!src) return src.error();
    Step deq;
    input = dequantised(x, deq);
    deq.info.layers = {i};
    steps_.push_back(std::move(deq));
  }
  auto read_x = [&](Step& step, int arg) {
    if (float_input)
      use(step, arg, flat, x);
    else
      step.args[arg] = memory(flat, engine_, input.get_data_handle());
  };

  const dnnl::binary::primitive_desc spd(dnnl::binary::desc(dnnl::algorithm::binary_mul, flat, flat, flat), base_attr(),
                                         engine_);
  const memory squares(flat, engine_);
  Step square;
  square.primitive = dnnl::binary(spd);
  read_x(square, DNNL_ARG_SRC_0);
  read_x(square, DNNL_ARG_SRC_1);
  square.args[DNNL_ARG_DST] = squares;
  push(std::move(square), "binary mul", spd, {i});

  dnnl::primitive_attr rattr = base_attr();
  dnnl::post_ops ops;
  ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_sqrt, 0.0f, 0.0f);
  ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_clip, layer.eps, std::numeric_limits<float>::max());
  rattr.set_post_ops(ops);
  const dnnl::reduction::primitive_desc rpd(
      dnnl::reduction::desc(dnnl::algorithm::reduction_sum, flat, scalar, 0.0f, 0.0f), rattr, engine_);
  const memory norm(scalar, engine_);
  Step reduce;
  reduce.primitive = dnnl::reduction(rpd);
  reduce.args[DNNL_ARG_SRC] = squares;
  reduce.args[DNNL_ARG_DST] = norm;
  push(std::move(reduce), "reduction sum", rpd, {i});

  const dnnl::binary::primitive_desc dpd(dnnl::binary::desc(dnnl::algorithm::binary_div, flat, scalar, flat),
                                         base_attr(), engine_);
  Step divide;
  divide.primitive = dnnl::binary(dpd);
  read_x(divide, DNNL_ARG_SRC_0);
  divide.args[DNNL_ARG_SRC_1] = norm;
  define(layer.output, true, float_md(shapes[layer.output]));
  use(divide, DNNL_ARG_DST, flat, layer.output);
  push(std::move(divide), "binary div", dpd, {i});
  return ok_status();
}

// The input reorder (planar float quantised into the layout its first
// reader chose) goes first; each u8 output is dequantised into planar float.
Status Executor::input_and_outputs() {
  const nn::TensorQuant& q0 = quant_[0];
  if (!values_[0].defined) define(0, false, memory::desc(dims_of(shapes[0]), dt::u8, tag::nhwc));
  const memory::desc planar(dims_of(shapes[0]), dt::f32, tag::nchw);
  input_ = memory(planar, engine_, nullptr);
  dnnl::primitive_attr attr = base_attr();
  attr.set_output_scales(0, {1.0f / q0.scale});
  if (q0.zero_point != 0) attr.set_zero_points(DNNL_ARG_DST, 0, {q0.zero_point});
  const dnnl::reorder::primitive_desc pd(engine_, planar, engine_, values_[0].md, attr);
  Step in;
  in.primitive = dnnl::reorder(pd);
  in.args[DNNL_ARG_SRC] = input_;
  use(in, DNNL_ARG_DST, values_[0].md, 0);
  in.scratchpad = pd.scratchpad_desc();
  in.info = {{}, "reorder (quantise input)", pd.impl_info_str()};
  steps_.insert(steps_.begin(), std::move(in));

  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const std::uint32_t t = outputs[o];
    const Value& v = values_[t];
    if (v.is_float && v.external == output_buffers[o].data()) continue;  // written there by its producer
    const memory::desc dst_md(dims_of(shapes[t]), dt::f32, tag::nchw);
    dnnl::primitive_attr out_attr = base_attr();
    memory::desc src_md = v.is_float ? float_md(shapes[t]) : v.md;
    if (!v.is_float) {
      out_attr.set_output_scales(0, {quant_[t].scale});
      if (quant_[t].zero_point != 0) out_attr.set_zero_points(DNNL_ARG_SRC, 0, {quant_[t].zero_point});
    }
    const dnnl::reorder::primitive_desc opd(engine_, src_md, engine_, dst_md, out_attr);
    Step out;
    out.primitive = dnnl::reorder(opd);
    use(out, DNNL_ARG_SRC, src_md, t);
    out.args[DNNL_ARG_DST] = memory(dst_md, engine_, output_buffers[o].data());
    out.scratchpad = opd.scratchpad_desc();
    out.info = {{}, v.is_float ? "reorder (copy output)" : "reorder (dequantise output)", opd.impl_info_str()};
    steps_.push_back(std::move(out));
  }
  return ok_status();
}

Status Executor::build(const nn::Model& model, const OnednnOptions& options) {
  if (Status s = nn::validate_model(model); !s) return invalid(s.error().message);
  if (!model.quant) return invalid("the model has no int8 section (run sparseface nn quantize)");
  model_ = &model;
  options_ = options;
  shapes = model.tensors;
  outputs = model.outputs;
  quant_ = model.quant->tensors;
  layers_ = model.layers;
  values_.assign(shapes.size(), Value{});
  readers_.assign(shapes.size(), {});
  done_.assign(model.layers.size(), false);
  for (std::size_t i = 0; i < model.layers.size(); ++i)
    for (std::uint32_t t : model.layers[i].inputs) readers_[t].push_back(i);
  for (std::uint32_t t : outputs) output_buffers.emplace_back(shapes[t].elements(), 0.0f);

  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    if (done_[i]) continue;  // a residual add carried out by its convolution
    const nn::Layer& layer = model.layers[i];
    Status s = ok_status();
    switch (layer.kind) {
      case nn::LayerKind::kConv2d: s = conv(i); break;
      // Inside the network an int8 1 x 1 convolution: oneDNN's int8 inner
      // product (gemm_s8u8s32) was slower there (bench/README.md, "Against
      // oneDNN called directly").
      case nn::LayerKind::kFullyConnected: s = is_output(layer.output) ? float_head(i) : conv(i); break;
      case nn::LayerKind::kAdd: s = add(i); break;
      case nn::LayerKind::kMaxPool: s = pool(i); break;
      case nn::LayerKind::kGlobalAvgPool: s = global_pool(i); break;
      case nn::LayerKind::kFlatten: s = flatten(i); break;
      case nn::LayerKind::kL2Normalize: s = l2_normalize(i); break;
      case nn::LayerKind::kAvgPool:
        return invalid("layer " + std::to_string(i) + ": no int8 windowed average pooling (our runtime has none)");
    }
    if (!s) return s;
  }
  if (Status s = input_and_outputs(); !s) return s;
  model_ = nullptr;
  for (const Step& s : steps_) infos.push_back(s.info);
  return ok_status();
}

// One arena for the activations, planned as our runtime plans its own, on a
// copy of the graph in which every layer reads and writes storages: a fused
// add's output and a flatten's share their input's bytes (size 0 of their own).
Status Executor::bind() {
  nn::Model plan;
  plan.tensors = shapes;
  std::vector<std::size_t> bytes(shapes.size(), 0);
  for (std::uint32_t t = 0; t < shapes.size(); ++t) {
    const Value& v = values_[t];
    if (v.defined && v.storage == t && v.external == nullptr) bytes[t] = v.md.get_size();
  }
  auto in_arena = [&](std::uint32_t t) { return values_[t].defined && values_[t].external == nullptr; };
  for (const nn::Layer& layer : layers_) {
    nn::Layer l;
    l.output = layer.output;
    for (std::uint32_t t : layer.inputs)
      if (in_arena(t)) l.inputs.push_back(values_[t].storage);
    plan.layers.push_back(l);
  }
  for (std::uint32_t t : outputs)
    if (in_arena(t)) plan.outputs.push_back(values_[t].storage);
  const nn::ArenaPlan arena = nn::plan_arena(plan, bytes);
  arena_ = AlignedBuffer<std::uint8_t>(std::max<std::size_t>(arena.bytes, 1));
  arena_bytes = arena.bytes;
  std::size_t scratch = 1;
  for (const Step& s : steps_) scratch = std::max(scratch, s.scratchpad.get_size());
  scratchpad_ = AlignedBuffer<std::uint8_t>(scratch);
  for (Step& s : steps_) {
    for (const TensorArg& a : s.tensors) {
      // Every view of a storage is its producer's layout or a flat view of
      // the same bytes; a larger one would be a mapping bug, not a run error.
      if (a.md.get_size() > bytes[a.storage])
        return invalid(s.info.primitive + " reads or writes past tensor " + std::to_string(a.storage) + "'s bytes");
      s.args[a.arg] = memory(a.md, engine_, arena_.data() + arena.offsets[a.storage]);
    }
    if (s.scratchpad.get_size() > 0) s.args[DNNL_ARG_SCRATCHPAD] = memory(s.scratchpad, engine_, scratchpad_.data());
  }
  return ok_status();
}

void Executor::run_once(std::span<Step> some) {
  for (Step& s : some) s.primitive.execute(stream_, s.args);
  stream_.wait();
}

Result<std::span<const float>> Executor::run(std::span<const float> input) {
  if (input.size() != shapes[0].elements())
    return Error{ErrorCode::kInvalidArgument, "network input has " + std::to_string(input.size()) +
                                                  " values, the model takes " + std::to_string(shapes[0].elements())};
  onednn_use_one_thread();
  try {
    input_.set_data_handle(const_cast<float*>(input.data()));
    run_once(steps_);
  } catch (const dnnl::error& e) {
    return invalid(std::string("execution failed: ") + e.what());
  }
  return std::span<const float>(output_buffers[0]);
}

void Executor::run_step(std::size_t i) {
  onednn_use_one_thread();
  run_once(std::span(steps_).subspan(i, 1));
}

}  // namespace

struct OnednnNetwork::State {
  Executor executor;
};

OnednnNetwork::OnednnNetwork(std::unique_ptr<State> state) : state_(std::move(state)) {}
OnednnNetwork::OnednnNetwork(OnednnNetwork&&) noexcept = default;
OnednnNetwork& OnednnNetwork::operator=(OnednnNetwork&&) noexcept = default;
OnednnNetwork::~OnednnNetwork() = default;

Result<OnednnNetwork> OnednnNetwork::create(const nn::Model& model, OnednnOptions options) {
  // oneDNN sizes its work split by the thread count when a primitive is
  // made, so one thread is set before anything is created.
  onednn_use_one_thread();
  try {
    auto state = std::make_unique<State>();
    if (Status s = state->executor.build(model, options); !s) return s.error();
    if (Status s = state->executor.bind(); !s) return s.error();
    return OnednnNetwork(std::move(state));
  } catch (const dnnl::error& e) {
    return invalid(std::string("oneDNN refused a primitive: ") + e.what());
  }
}

const nn::TensorShape& OnednnNetwork::input_shape() const { return state_->executor.shapes[0]; }
std::size_t OnednnNetwork::output_count() const { return state_->executor.outputs.size(); }
const nn::TensorShape& OnednnNetwork::output_shape(std::size_t i) const {
  return state_->executor.shapes[state_->executor.outputs[i]];
}
Result<std::span<const float>> OnednnNetwork::run(std::span<const float> input) { return state_->executor.run(input); }
std::span<const float> OnednnNetwork::output(std::size_t i) const { return state_->executor.output_buffers[i]; }
const std::vector<OnednnStep>& OnednnNetwork::steps() const { return state_->executor.infos; }
void OnednnNetwork::run_step(std::size_t i) { state_->executor.run_step(i); }
std::size_t OnednnNetwork::arena_bytes() const { return state_->executor.arena_bytes; }

std::string onednn_version() {
  const dnnl_version_t* v = dnnl::version();
  return std::to_string(v->major) + "." + std::to_string(v->minor) + "." + std::to_string(v->patch);
}

}  // namespace sparseface
