#include "apps/cmd_nn.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/options.h"
#include "nn/kernels/isa.h"
#include "nn/model_file.h"
#include "nn/quantize.h"

namespace sparseface::apps {
namespace {

struct QuantizeArgs {
  std::string model;
  std::string calibration;
  std::string out;
  std::string method = "minmax";
  double percentile = 99.99;
  int weight_bits = 8;
  int activation_bits = 8;
  std::string isa;  // empty: SPARSEFACE_NN_ISA or the CPU's best
  bool json = false;
};

int fail(const std::string& message) {
  std::cerr << "sparseface nn quantize: " << message << "\n";
  return kExitFailure;
}

std::string format_table(const nn::QuantizationReport& r, const nn::Model& m, int weight_bits, int activation_bits) {
  char line[320];
  std::snprintf(line, sizeof line,
                "weights: %d-bit, symmetric per output channel, levels [-%d, %d] (w max: the layer's largest |level|)\n"
                "activations: %s (codes: the output's largest code)\n",
                weight_bits, nn::weight_levels(weight_bits), nn::weight_levels(weight_bits),
                activation_bits == 7 ? "7-bit where convolutions read (codes [0, 127]), 8-bit elsewhere" : "8-bit");
  std::string s = line;
  s += "layer  kind              out tensor (c x h x w)  w max  codes   added: rel RMS   cosine   through: rel RMS   "
       "cosine\n";
  for (const nn::LayerError& e : r.layers) {
    const nn::TensorShape t = m.tensors[e.output];
    const std::string shape = std::to_string(t.c) + " x " + std::to_string(t.h) + " x " + std::to_string(t.w);
    const std::string wmax = e.weight_max > 0 ? std::to_string(e.weight_max) : "-";
    std::snprintf(line, sizeof line, "%5zu  %-16s  %4u (%-15s)  %5s  %5d  %15.5f  %8.5f  %17.5f  %8.5f\n", e.layer,
                  nn::to_string(e.kind), e.output, shape.c_str(), wmax.c_str(), e.quant.max_code, e.added_relative_rms,
                  e.added_cosine, e.through_relative_rms, e.through_cosine);
    s += line;
  }
  double worst = 1.0, mean = 0.0;
  for (double c : r.output_cosines) {
    worst = std::min(worst, c);
    mean += c / static_cast<double>(r.output_cosines.size());
  }
  std::snprintf(line, sizeof line, "output cosine int8 vs fp32 over %zu inputs: mean %.5f, worst %.5f\n",
                r.output_cosines.size(), mean, worst);
  return s + line;
}

std::string format_json(const nn::QuantizationReport& r, const nn::Model& m, const QuantizeArgs& a, Isa isa) {
  nlohmann::json j;
  j["model"] = a.model;
  j["out"] = a.out;
  j["method"] = a.method;
  if (a.method == "percentile") j["percentile"] = a.percentile;
  j["weight_bits"] = a.weight_bits;
  j["activation_bits"] = a.activation_bits;
  j["isa"] = to_string(isa);
  j["output_cosines"] = r.output_cosines;
  for (const nn::LayerError& e : r.layers) {
    const nn::TensorShape t = m.tensors[e.output];
    const nn::TensorQuant& q = e.quant;
    j["layers"].push_back({{"layer", e.layer},
                           {"kind", nn::to_string(e.kind)},
                           {"output", e.output},
                           {"shape", {t.c, t.h, t.w}},
                           {"scale", q.scale},
                           {"zero_point", q.zero_point},
                           {"weight_max", e.weight_max},
                           {"max_code", q.max_code},
                           {"added_relative_rms", e.added_relative_rms},
                           {"added_cosine", e.added_cosine},
                           {"through_relative_rms", e.through_relative_rms},
                           {"through_cosine", e.through_cosine}});
  }
  return j.dump(2);
}

int run_quantize(const QuantizeArgs& a) {
  Result<nn::Model> model = nn::read_model(a.model);
  if (!model) return fail(model.error().message);
  Result<std::vector<float>> inputs = nn::read_calibration_file(a.calibration, model->tensors[0]);
  if (!inputs) return fail(inputs.error().message);
  Result<Isa> isa = a.isa.empty() ? isa_from_environment() : parse_isa(a.isa);
  if (!isa) return fail(isa.error().message);
  nn::CalibrationOptions options;
  options.method = a.method == "percentile" ? nn::RangeMethod::kPercentile : nn::RangeMethod::kMinMax;
  options.percentile = a.percentile;
  options.weight_bits = a.weight_bits;
  options.activation_bits = a.activation_bits;
  Result<nn::QuantParams> q = nn::calibrate(*model, *inputs, options);
  if (!q) return fail(q.error().message);
  model->quant = *q;
  Result<nn::QuantizationReport> report = nn::measure_quantization_error(*model, *inputs, *isa);
  if (!report) return fail(report.error().message);
  if (Status s = nn::write_model(a.out, *model); !s) return fail(s.error().message);
  if (a.json) {
    std::cout << format_json(*report, *model, a, *isa) << "\n";
  } else {
    std::cout << format_table(*report, *model, a.weight_bits, a.activation_bits) << "wrote " << a.out << " ("
              << a.method << " ranges from " << inputs->size() / model->tensors[0].elements()
              << " calibration inputs, errors on the " << to_string(*isa) << " kernels)\n";
  }
  return kExitOk;
}

}  // namespace

void add_nn_command(CLI::App& app, int& exit_code) {
  CLI::App* nn_app = app.add_subcommand("nn", "Tools for the int8 runtime's model files (nn/FORMAT.md)");
  nn_app->require_subcommand(1);
  auto args = std::make_shared<QuantizeArgs>();
  CLI::App* q = nn_app->add_subcommand(
      "quantize",
      "Post-training quantisation: an fp32 model and calibration inputs in, the model with its int8 section out, "
      "with the error each layer adds (relative RMS and cosine against fp32, on the calibration inputs: 'added' "
      "runs the layer alone on fp32 inputs, 'through' the whole int8 network up to it)");
  q->add_option("-m,--model", args->model, "fp32 model file (from train/export_nn.py)")->required();
  q->add_option("-c,--calibration", args->calibration,
                "Calibration inputs: raw little-endian float32, N x C x H x W of the model's input shape")
      ->required();
  q->add_option("-o,--out", args->out, "Model file to write (the fp32 model plus its int8 section)")->required();
  q->add_option("--method", args->method, "Activation ranges: minmax, or percentile of each end")
      ->capture_default_str()
      ->check(CLI::IsMember({"minmax", "percentile"}));
  q->add_option("--percentile", args->percentile, "With --method percentile: the share of values kept, in (50, 100]")
      ->capture_default_str()
      ->check(CLI::Range(50.000001, 100.0));
  q->add_option("--weight-bits", args->weight_bits,
                "Weight levels: 8 ([-127, 127]) or 7 ([-63, 63], scale = max |w| / 63: coarser, but the AVX2-only "
                "kernels then run every layer on their exact vpmaddubsw path)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8}));
  q->add_option("--activation-bits", args->activation_bits,
                "Activation codes: 8 ([0, 255] everywhere), or 7 ([0, 127] on every tensor a convolution reads, over "
                "the same ranges; with --weight-bits 7 the AVX2-only kernels then run every convolution on two "
                "vpmaddubsw added in 16 bits, about 1.2x faster; the file is then format version 2)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8}));
  q->add_option("--isa", args->isa,
                "Kernel path for the error report: scalar, avx2-madd, avx2, avx512, neon "
                "(default: SPARSEFACE_NN_ISA, else the CPU's best)");
  q->add_flag("--json", args->json, "Print the report as JSON");
  q->callback([args, &exit_code] { exit_code = run_quantize(*args); });
  add_nn_info_command(*nn_app, exit_code);
}

}  // namespace sparseface::apps
