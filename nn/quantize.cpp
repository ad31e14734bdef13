#include "nn/quantize.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <limits>

#include "nn/int8_network.h"
#include "nn/network.h"

namespace sparseface::nn {
namespace {

constexpr std::size_t kBins = 4096;

struct Range {
  float lo = std::numeric_limits<float>::infinity();
  float hi = -std::numeric_limits<float>::infinity();
};

// Counts of values in [lo, 0) and [0, hi] separately, so each end's
// percentile is read from its own side.
struct Histogram {
  std::vector<std::uint64_t> negative = std::vector<std::uint64_t>(kBins, 0);
  std::vector<std::uint64_t> positive = std::vector<std::uint64_t>(kBins, 0);
  std::uint64_t total = 0;
};

std::size_t bin_of(float v, float extent) {
  if (extent <= 0.0f) return 0;
  return std::min(kBins - 1, static_cast<std::size_t>(static_cast<double>(v / extent) * kBins));
}

// The value below which `share` of the side's count lies (upper bin edge).
float side_percentile(const std::vector<std::uint64_t>& bins, std::uint64_t total, double share, float extent) {
  const double want = share * static_cast<double>(total);
  double seen = 0.0;
  for (std::size_t b = 0; b < kBins; ++b) {
    seen += static_cast<double>(bins[b]);
    if (seen >= want) return extent * static_cast<float>(b + 1) / kBins;
  }
  return extent;
}

TensorQuant quant_of(float lo, float hi) {
  lo = std::min(lo, 0.0f);
  hi = std::max(hi, 0.0f);
  TensorQuant q;
  q.scale = (hi - lo) / 255.0f;
  // A tensor that is always 0 gets the range [0, 1]; tiny ranges are widened
  // so that no requantisation multiplier leaves the fixed-point range.
  if (q.scale == 0.0f) q.scale = 1.0f / 255.0f;
  q.scale = std::max(q.scale, 1e-8f);
  q.zero_point = static_cast<std::int32_t>(std::clamp(std::round(-lo / q.scale), 0.0f, 255.0f));
  return q;
}

std::size_t input_count(std::span<const float> inputs, const TensorShape& shape) {
  return inputs.size() / shape.elements();
}

// Over the values of one or many runs: error^2, reference^2, ours^2 and
// their dot product; the relative RMS error and the cosine from them.
struct ErrorSums {
  double err = 0, ref = 0, mine = 0, dot = 0;
  void add(std::span<const float> ours, std::span<const float> reference) {
    for (std::size_t i = 0; i < ours.size(); ++i) {
      const double a = ours[i], b = reference[i];
      err += (a - b) * (a - b);
      ref += b * b;
      mine += a * a;
      dot += a * b;
    }
  }
  double rms() const { return ref > 0 ? std::sqrt(err / ref) : std::sqrt(err); }
  double cosine() const { return ref > 0 && mine > 0 ? dot / std::sqrt(ref * mine) : (err == 0 ? 1.0 : 0.0); }
};

void compare(std::span<const float> ours, std::span<const float> reference, double& relative_rms, double& cosine) {
  ErrorSums sums;
  sums.add(ours, reference);
  relative_rms = sums.rms();
  cosine = sums.cosine();
}

}  // namespace

Result<QuantParams> calibrate(const Model& model, std::span<const float> inputs, const CalibrationOptions& options) {
  const TensorShape& in_shape = model.tensors.at(0);
  const std::size_t n = input_count(inputs, in_shape);
  if (n == 0 || inputs.size() % in_shape.elements() != 0)
    return Error{ErrorCode::kInvalidArgument, "calibration data is not a whole number of inputs of the model's shape"};
  if (options.method == RangeMethod::kPercentile && !(options.percentile > 50.0 && options.percentile <= 100.0))
    return Error{ErrorCode::kInvalidArgument, "percentile must lie in (50, 100]"};
  if (options.activation_bits != 7 && options.activation_bits != 8)
    return Error{ErrorCode::kInvalidArgument, "activation bits must be 7 or 8"};
  Result<std::vector<std::vector<float>>> scales = weight_scales(model, options.weight_bits);
  if (!scales) return scales.error();
  Result<Network> net = Network::create(model, NetworkOptions{.keep_every_tensor = true});
  if (!net) return net.error();
  const std::size_t tensors = model.tensors.size();
  std::vector<Range> ranges(tensors);
  auto each_input = [&](auto&& visit) -> Status {
    for (std::size_t k = 0; k < n; ++k) {
      Result<std::span<const float>> out = net->run(inputs.subspan(k * in_shape.elements(), in_shape.elements()));
      if (!out) return out.error();
      for (std::size_t t = 0; t < tensors; ++t) visit(t, net->tensor(t));
    }
    return ok_status();
  };
  Status first = each_input([&](std::size_t t, std::span<const float> v) {
    for (float x : v) {
      ranges[t].lo = std::min(ranges[t].lo, x);
      ranges[t].hi = std::max(ranges[t].hi, x);
    }
  });
  if (!first) return first.error();
  for (const Range& r : ranges)
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi))
      return Error{ErrorCode::kInvalidArgument, "calibration gives values that are not finite"};
  if (options.method == RangeMethod::kPercentile) {
    std::vector<Histogram> hist(tensors);
    Status second = each_input([&](std::size_t t, std::span<const float> v) {
      for (float x : v) {
        if (x < 0.0f)
          ++hist[t].negative[bin_of(-x, -ranges[t].lo)];
        else
          ++hist[t].positive[bin_of(x, ranges[t].hi)];
        ++hist[t].total;
      }
    });
    if (!second) return second.error();
    const double share = options.percentile / 100.0;
    for (std::size_t t = 0; t < tensors; ++t) {
      const Histogram& h = hist[t];
      std::uint64_t neg = 0, pos = 0;
      for (std::size_t b = 0; b < kBins; ++b) {
        neg += h.negative[b];
        pos += h.positive[b];
      }
      // Each end keeps the share of its own side's values.
      if (neg > 0) ranges[t].lo = -side_percentile(h.negative, neg, share, -ranges[t].lo);
      if (pos > 0) ranges[t].hi = side_percentile(h.positive, pos, share, ranges[t].hi);
    }
  }
  QuantParams q;
  for (const Range& r : ranges) q.tensors.push_back(quant_of(r.lo, r.hi));
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    const Layer& layer = model.layers[i];
    if (layer.kind == LayerKind::kMaxPool || layer.kind == LayerKind::kFlatten)
      q.tensors[layer.output] = q.tensors[layer.inputs[0]];
  }
  q.weight_scales = std::move(scales).value();
  if (options.activation_bits == 7) {
    // The runtime's own rule and derivation (activation_params), so that this
    // file runs exactly as the 8-bit one does with activation_bits = 7.
    Model with_quant = model;
    with_quant.quant = q;
    q.tensors = activation_params(with_quant, 7);
  }
  return q;
}

Result<std::vector<std::vector<float>>> weight_scales(const Model& model, int weight_bits) {
  if (weight_bits != 7 && weight_bits != 8) return Error{ErrorCode::kInvalidArgument, "weight bits must be 7 or 8"};
  const float levels = static_cast<float>(weight_levels(weight_bits));
  std::vector<std::vector<float>> all;
  for (const Layer& layer : model.layers) {
    std::vector<float> scales;
    if (layer.kind == LayerKind::kConv2d || layer.kind == LayerKind::kFullyConnected) {
      const std::size_t out_c = model.tensors[layer.output].c;
      const std::size_t per = layer.weight_count / out_c;
      for (std::size_t o = 0; o < out_c; ++o) {
        float peak = 0.0f;
        for (std::size_t k = 0; k < per; ++k)
          peak = std::max(peak, std::abs(model.weights[layer.weight_offset + o * per + k]));
        scales.push_back(peak > 0.0f ? peak / levels : 1.0f);
      }
    }
    all.push_back(std::move(scales));
  }
  return all;
}

Result<QuantizationReport> measure_quantization_error(const Model& quantized, std::span<const float> inputs, Isa isa) {
  const TensorShape& in_shape = quantized.tensors.at(0);
  const std::size_t n = input_count(inputs, in_shape);
  if (n == 0 || inputs.size() % in_shape.elements() != 0)
    return Error{ErrorCode::kInvalidArgument, "inputs are not a whole number of inputs of the model's shape"};
  Result<Network> fp32 = Network::create(quantized, NetworkOptions{.keep_every_tensor = true});
  if (!fp32) return fp32.error();
  // Two int8 networks: one run whole ("through"), one fed fp32 tensors layer by layer ("added").
  // Every layer on its own (fuse_residual_add false, whatever the default):
  // the report reads each layer's output and runs layers alone.
  const NetworkOptions options{.keep_every_tensor = true, .fuse_residual_add = false};
  Result<Int8Network> whole = Int8Network::create(quantized, isa, options);
  if (!whole) return whole.error();
  Result<Int8Network> alone = Int8Network::create(quantized, isa, options);
  if (!alone) return alone.error();

  const std::size_t layers = quantized.layers.size();
  // Per layer, over all inputs.
  std::vector<ErrorSums> added(layers), through(layers);
  QuantizationReport report;
  std::vector<float> buffer;
  for (std::size_t k = 0; k < n; ++k) {
    const std::span<const float> input = inputs.subspan(k * in_shape.elements(), in_shape.elements());
    Result<std::span<const float>> f = fp32->run(input);
    if (!f) return f.error();
    Result<std::span<const float>> q = whole->run(input);
    if (!q) return q.error();
    double rms = 0.0, cosine = 0.0;
    compare(*q, *f, rms, cosine);
    report.output_cosines.push_back(cosine);
    for (std::size_t i = 0; i < layers; ++i) {
      const Layer& layer = quantized.layers[i];
      const std::span<const float> reference = fp32->tensor(layer.output);
      buffer.resize(reference.size());
      whole->dequantize_tensor(layer.output, buffer);
      through[i].add(buffer, reference);
      for (std::uint32_t t : layer.inputs) alone->set_tensor(t, fp32->tensor(t));
      alone->run_layer(i);
      alone->dequantize_tensor(layer.output, buffer);
      added[i].add(buffer, reference);
    }
  }
  for (std::size_t i = 0; i < layers; ++i) {
    const Layer& layer = quantized.layers[i];
    report.layers.push_back(LayerError{i, layer.kind, layer.output, int8_weight_max(quantized, i),
                                       whole->tensor_quant(layer.output), added[i].rms(), added[i].cosine(),
                                       through[i].rms(), through[i].cosine()});
  }
  return report;
}

Result<std::vector<float>> read_calibration_file(const std::filesystem::path& path, const TensorShape& input) {
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) return Error{ErrorCode::kIo, "cannot open calibration file " + path.string()};
  const auto bytes = static_cast<std::size_t>(file.tellg());
  const std::size_t per_input = input.elements() * sizeof(float);
  if (bytes == 0 || bytes % per_input != 0)
    return Error{ErrorCode::kInvalidArgument,
                 path.string() + ": " + std::to_string(bytes) + " bytes is not a whole number of float32 inputs of " +
                     std::to_string(input.c) + " x " + std::to_string(input.h) + " x " + std::to_string(input.w)};
  std::vector<std::uint8_t> raw(bytes);
  file.seekg(0);
  if (!file.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(bytes)))
    return Error{ErrorCode::kIo, "read failed: " + path.string()};
  std::vector<float> values(bytes / sizeof(float));
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint32_t v = 0;
    for (int b = 0; b < 4; ++b) v |= std::uint32_t{raw[i * 4 + static_cast<std::size_t>(b)]} << (8 * b);
    values[i] = std::bit_cast<float>(v);
    if (!std::isfinite(values[i]))
      return Error{ErrorCode::kInvalidArgument, path.string() + ": value " + std::to_string(i) + " is not finite"};
  }
  return values;
}

}  // namespace sparseface::nn
