// `sparseface nn info FILE`: what a model file holds, read and validated as
// the runtime reads it: format version, shapes, layers by kind, parameters
// and multiply-accumulates, and the int8 section's widths (the weights'
// largest level, how many tensors carry 7-bit activations). A damaged file
// is exit code 1 with the reader's reason, as for every tool.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "apps/cmd_nn.h"
#include "apps/options.h"
#include "nn/int8_network.h"
#include "nn/model_file.h"
#include "nn/quantize.h"

namespace sparseface::apps {
namespace {

struct InfoArgs {
  std::string model;
  bool json = false;
};

struct Int8Summary {
  int weight_max = 0;         // the largest |int8 weight level| over the int8 layers
  int weight_bits = 8;        // 7 when every level lies in [-63, 63]
  std::size_t seven_bit = 0;  // tensors whose codes stop at 127
};

Int8Summary summarise_int8(const nn::Model& m) {
  Int8Summary s;
  for (std::size_t i = 0; i < m.layers.size(); ++i) s.weight_max = std::max(s.weight_max, nn::int8_weight_max(m, i));
  s.weight_bits = s.weight_max <= nn::weight_levels(7) ? 7 : 8;
  for (const nn::TensorQuant& q : m.quant->tensors) s.seven_bit += q.max_code <= 127;
  return s;
}

// The header's version field (bytes 8..11, little-endian) of a file that
// read_model has already accepted.
std::uint32_t header_version(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  unsigned char b[12] = {};
  f.read(reinterpret_cast<char*>(b), sizeof b);
  return std::uint32_t{b[8]} | std::uint32_t{b[9]} << 8 | std::uint32_t{b[10]} << 16 | std::uint32_t{b[11]} << 24;
}

std::string shape_text(const nn::TensorShape& t) {
  return std::to_string(t.c) + " x " + std::to_string(t.h) + " x " + std::to_string(t.w);
}

int run_info(const InfoArgs& a) {
  Result<nn::Model> model = nn::read_model(a.model);
  if (!model) {
    std::cerr << "sparseface nn info: " << model.error().message << "\n";
    return kExitFailure;
  }
  const nn::Model& m = *model;
  std::map<std::string, int> kinds;
  for (const nn::Layer& l : m.layers) ++kinds[nn::to_string(l.kind)];
  const double mmac = static_cast<double>(nn::multiply_accumulates(m)) / 1e6;
  const std::uint32_t version = header_version(a.model);
  std::optional<Int8Summary> int8;
  if (m.quant) int8 = summarise_int8(m);

  if (a.json) {
    nlohmann::json j;
    j["model"] = a.model;
    j["format_version"] = version;
    j["input"] = {m.tensors[0].c, m.tensors[0].h, m.tensors[0].w};
    for (std::uint32_t t : m.outputs) j["outputs"].push_back({m.tensors[t].c, m.tensors[t].h, m.tensors[t].w});
    j["layers"] = m.layers.size();
    j["layer_kinds"] = kinds;
    j["tensors"] = m.tensors.size();
    j["parameters"] = m.weights.size();
    j["mmac"] = mmac;
    j["int8"] = nullptr;
    if (int8) {
      j["int8"] = nlohmann::json::object();
      j["int8"]["weight_max"] = int8->weight_max;
      j["int8"]["weight_bits"] = int8->weight_bits;
      j["int8"]["seven_bit_tensors"] = int8->seven_bit;
    }
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << "model: " << a.model << " (format version " << version << ")\n"
            << "input: " << shape_text(m.tensors[0]) << "\noutputs:";
  for (std::uint32_t t : m.outputs) std::cout << " " << shape_text(m.tensors[t]);
  std::cout << "\nlayers: " << m.layers.size() << " (";
  bool first = true;
  for (const auto& [kind, count] : kinds) {
    std::cout << (first ? "" : ", ") << count << " " << kind;
    first = false;
  }
  char line[160];
  std::snprintf(line, sizeof line, "); %zu tensors, %zu parameters, %.1f M multiply-accumulates\n", m.tensors.size(),
                m.weights.size(), mmac);
  std::cout << line;
  if (!int8) {
    std::cout << "int8 section: none (fp32 only; sparseface nn quantize adds one)\n";
    return kExitOk;
  }
  std::cout << "int8 section: weights " << int8->weight_bits << "-bit (largest level " << int8->weight_max
            << "), activations "
            << (int8->seven_bit > 0
                    ? "7-bit on " + std::to_string(int8->seven_bit) + " of " + std::to_string(m.tensors.size()) +
                          " tensors (codes [0, 127]), 8-bit on the rest"
                    : std::string("8-bit"))
            << "\n";
  return kExitOk;
}

}  // namespace

void add_nn_info_command(CLI::App& nn_app, int& exit_code) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* info = nn_app.add_subcommand(
      "info",
      "What a model file holds: format version, shapes, layers, parameters, multiply-accumulates and the "
      "int8 section's widths (the file is read and validated as the runtime reads it)");
  info->add_option("model", args->model, "Model file (.sfnn)")->required();
  info->add_flag("--json", args->json, "Print it as JSON");
  info->callback([args, &exit_code] { exit_code = run_info(*args); });
}

}  // namespace sparseface::apps
