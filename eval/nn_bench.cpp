#include "eval/nn_bench.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "nn/int8_network.h"
#include "nn/kernels/peak.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "nn/random_resnet.h"

#if defined(SPARSEFACE_HAVE_ONEDNN)
#include "baselines/onednn/onednn_network.h"
#include "baselines/onednn/onednn_threads.h"
#endif

namespace sparseface::eval {
namespace {

using Row = NnBenchRow;

// Our network's convolutions counted by the dot-product kernel each got
// ({"ubsw": 20, "madd": 1}): whether a 7-bit network really runs ubsw.
nlohmann::json dot_kernel_counts(const nn::Int8Network& net) {
  std::map<std::string, int> counts;
  for (const PackedConv& c : net.convolutions()) ++counts[to_string(c.dot_kernel())];
  return counts;
}

// max |ours - theirs| over output 0, in steps of the output tensor's scale,
// and whether every value is the same.
nlohmann::json output_agreement(std::span<const float> ours, std::span<const float> theirs, float quantum,
                                const std::string& against) {
  double worst = 0.0;
  std::size_t differing = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    worst = std::max(worst, std::abs(double{ours[i]} - double{theirs[i]}) / double{quantum});
    differing += ours[i] != theirs[i];
  }
  return {{"against", std::string("ours_int8_") + against},
          {"max_quanta", worst},
          {"differing", differing},
          {"values", ours.size()},
          {"identical", differing == 0 && ours.size() == theirs.size()}};
}

void append_row(std::string& out, const Row& r) {
  std::string note;
  if (r.kernels.is_object())
    for (const auto& [kernel, count] : r.kernels.items()) note += " " + kernel + ":" + std::to_string(count.get<int>());
  if (r.agreement.is_object()) {
    char text[96];
    std::snprintf(text, sizeof text, " vs ours: %s, up to %.2f quanta",
                  r.agreement["identical"].get<bool>() ? "identical" : "differs",
                  r.agreement["max_quanta"].get<double>());
    note += text;
  }
  char line[512];
  std::snprintf(line, sizeof line, "%-22s %-24s %9.3f ms %8.1f GMAC/s   cpu %9.3f ms %8.1f GMAC/s%s\n",
                r.network.c_str(), r.path.c_str(), r.t.ms, r.mmac / r.t.ms, r.t.cpu_ms, r.mmac / r.t.cpu_ms,
                note.c_str());
  out += line;
}

#if defined(SPARSEFACE_HAVE_ONEDNN)
// Per primitive kind, the implementations oneDNN chose (DNNL_VERBOSE's names).
nlohmann::json implementations(const OnednnNetwork& net) {
  std::map<std::string, std::set<std::string>> kinds;
  for (const OnednnStep& s : net.steps()) kinds[s.primitive].insert(s.implementation);
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [kind, names] : kinds) j[kind] = std::vector<std::string>(names.begin(), names.end());
  return j;
}

StepExecutor step_executor(OnednnNetwork& net, std::span<const float> input) {
  StepExecutor e;
  for (const OnednnStep& s : net.steps()) {
    e.step_layers.push_back(s.layers);
    e.step_names.push_back(s.primitive + " " + s.implementation);
  }
  e.run_step = [&net](std::size_t i) { net.run_step(i); };
  e.run = [&net, input] { (void)net.run(input); };
  return e;
}
#endif

// "ours_int8_avx2-madd" -> "ours int8 avx2-madd"; a network's suffix -> the widths.
std::string bar_label(const std::string& path, const std::string& suffix) {
  std::string label = path;
  std::replace(label.begin(), label.end(), '_', ' ');
  if (label.rfind("onednn", 0) == 0) label = "oneDNN" + label.substr(6);
  if (label.rfind("torch", 0) == 0) label = "PyTorch" + label.substr(5);
  if (suffix == "_w7") label += ", 7-bit weights";
  if (suffix == "_w7a7") label += ", 7-bit w and a";
  return label;
}

}  // namespace

// The CPU, for the record: figures from different machines do not compare.
// A VM's model name can be as vague as "AMD EPYC", so family and model too
// (AMD family 25 is Zen 3/4, 26 Zen 5).
std::string cpu_model() {
  std::ifstream info("/proc/cpuinfo");
  std::string name, family, model;
  auto value = [](const std::string& line) { return line.substr(line.find(':') + 2); };
  for (std::string line; (name.empty() || family.empty() || model.empty()) && std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0)
      name = value(line);
    else if (line.rfind("cpu family", 0) == 0)
      family = value(line);
    else if (line.rfind("model\t", 0) == 0)
      model = value(line);
  }
  if (name.empty()) return "unknown";
  return name + " (family " + family + ", model " + model + ")";
}

// One group per network: its rows (not the scalar reference's, tens of times
// off the scale) as times relative to oneDNN's int8 network with 8-bit weights
// and fused adds; without oneDNN, relative to our fastest 8-bit int8 row.
BarChart networks_chart(const NnBenchReport& report) {
  const std::vector<Row>& rows = report.rows;
  const nlohmann::json& torch_rows = report.torch_rows;
  const std::string& cpu = report.cpu;
  BarChart chart;
  chart.title = "sparseface bench nn: batch 1, one thread, " + cpu;
  chart.axis =
      "time relative to oneDNN int8 (8-bit weights, fused adds) of the same network (ratio; shorter is faster)";
  chart.kind_names = {"sparseface int8", "oneDNN", "other (fp32, PyTorch)"};
  chart.axis_max = 2.5;
  for (const nn::ResNetSpec& spec : nn::benchmark_networks()) {
    std::vector<std::pair<std::string, Row>> mine;  // (suffix, row)
    for (const Row& r : rows) {
      if (r.path == "ours_int8_scalar") continue;
      for (const std::string suffix : {"", "_w7", "_w7a7"}) {
        if (r.network == spec.name + suffix) mine.emplace_back(suffix, r);
      }
    }
    if (mine.empty()) continue;
    double base = 0.0;
    for (const auto& [suffix, r] : mine)
      if (suffix.empty() && r.path == "onednn_int8") base = r.t.ms;
    for (const auto& [suffix, r] : mine)
      if (base == 0.0 && suffix.empty() && r.path.rfind("ours_int8_", 0) == 0) base = r.t.ms;
    if (base <= 0.0) continue;
    BarGroup group;
    group.title = spec.name + " (" + std::to_string(spec.in_channels) + " x " + std::to_string(spec.size) + " x " +
                  std::to_string(spec.size) + ")";
    auto add = [&](const std::string& label, double ms, BarKind kind) {
      char t[64];
      std::snprintf(t, sizeof t, "%.3g ms (%.2f)", ms, ms / base);
      group.bars.push_back({label, ms / base, t, kind});
    };
    for (const auto& [suffix, r] : mine) {
      const BarKind kind = r.path.rfind("ours_int8", 0) == 0 ? BarKind::kOurs
                           : r.path.rfind("onednn", 0) == 0  ? BarKind::kTheirs
                                                             : BarKind::kOther;
      add(bar_label(r.path, suffix), r.t.ms, kind);
    }
    for (const auto& r : torch_rows)
      if (r["network"] == spec.name)
        add(bar_label(r["path"].get<std::string>(), ""), r["ms"].get<double>(), BarKind::kOther);
    chart.groups.push_back(std::move(group));
  }
  return chart;
}

Result<NnBenchReport> run_nn_bench(const NnBenchOptions& a) {
  NnBenchReport report;
  report.repeats = a.repeats;
  report.cpu = cpu_model();
  report.with_layers = a.layers;
  report.fuse_residual_add = a.fuse_residual_add;
  std::vector<Row>& rows = report.rows;
#if !defined(SPARSEFACE_HAVE_ONEDNN)
  if (a.layers) report.notes.push_back("--layers compares with oneDNN, and this build has no libdnnl");
#endif
#if defined(SPARSEFACE_HAVE_ONEDNN)
  const std::size_t threads_before = process_thread_count();
#endif
  // The dot-product peaks of this core (nn/kernels/peak.h), for the rows'
  // share of peak; on an AVX2-only CPU each of avx2-madd's three microkernels.
  nlohmann::json& peaks = report.peaks;
  peaks = nlohmann::json::object();
  for (Isa isa : available_isas()) {
    if (isa == Isa::scalar) continue;
    if (Result<PeakRate> p = measure_peak(isa)) peaks[to_string(isa)] = p->gmacs;
    if (isa == Isa::avx2_madd) {
      if (Result<PeakRate> p = measure_peak_avx2_ubsw()) peaks["avx2-madd-ubsw"] = p->gmacs;
      if (Result<PeakRate> p = measure_peak_avx2_ubsw_s16()) peaks["avx2-madd-ubsw-s16"] = p->gmacs;
    }
  }
  // 7-bit activations only with 7-bit weights: with 8-bit weights no
  // kernel gains from them (fits_ubsw_s16 needs both).
  std::vector<std::pair<int, int>> widths;
  for (int bits : a.weight_bits)
    for (int act : a.activation_bits)
      if (act == 8 || bits == 7) widths.emplace_back(bits, act);
  if (widths.empty()) {
    return Error{ErrorCode::kInvalidArgument, "7-bit activations run only with 7-bit weights (--weight-bits 7)"};
  }
  for (const nn::ResNetSpec& spec : nn::benchmark_networks()) {
    if (!a.only.empty() && spec.name != a.only) continue;
    const std::vector<float> input = nn::random_input({spec.in_channels, spec.size, spec.size}, 7);
    // One variant per weight quantisation: 8 bits, and 7 ("_w7": the
    // AVX2-only path's vpmaddubsw kernel on every layer, and oneDNN's
    // vpmaddubsw exact). Deques: the timed lambdas hold references.
    struct Variant {
      std::string name;
      nn::Model model;
      double mmac = 0;
      std::deque<nn::Int8Network> int8;  // SIMD paths, fastest last
#if defined(SPARSEFACE_HAVE_ONEDNN)
      std::deque<OnednnNetwork> onednn;  // sum post-ops, binary adds
#endif
      std::vector<std::size_t> rows;  // its entries in compared_rows
    };
    std::deque<Variant> variants;
    // Every SIMD int8 network of every variant, ours and oneDNN's, in one set
    // of interleaved rounds, so that the machine's load moves them alike. The
    // fp32 path and the scalar reference (slow by design: fewer runs) do not
    // depend on the weight bits: 8-bit rows only, each on its own.
    std::vector<std::function<void()>> compared;
    std::vector<Row> compared_rows;
    std::vector<Row> reference_rows;
    for (const auto& [bits, act] : widths) {
      Result<nn::Model> quantized = nn::quantized_resnet18(spec, input, bits);
      if (!quantized) return quantized.error();
      Variant& v = variants.emplace_back();
      v.model = std::move(quantized).value();
      v.name = bits == 8 ? spec.name : spec.name + "_w" + std::to_string(bits);
      if (act == 7) v.name += "a7";
      v.mmac = static_cast<double>(nn::multiply_accumulates(v.model)) / 1e6;
      // oneDNN runs the same network: the activation parameters our runtime
      // derives at load (activation_params()), written into its model.
      nn::Model theirs_model = v.model;
      theirs_model.quant->tensors = nn::activation_params(v.model, act);
      if (bits == 8) {
        Result<nn::Network> fp32 = nn::Network::create(v.model);
        if (!fp32) return fp32.error();
        reference_rows.push_back({v.name, "ours_fp32", median_ms([&] { (void)fp32->run(input); }, a.repeats), v.mmac,
                                  nullptr, nullptr, nullptr});
      }
      for (Isa isa : available_isas()) {
        if (isa == Isa::scalar && bits != 8) continue;
        Result<nn::Int8Network> net = nn::Int8Network::create(
            v.model, isa, nn::NetworkOptions{.activation_bits = act, .fuse_residual_add = a.fuse_residual_add});
        if (!net) return net.error();
        const std::string path = std::string("ours_int8_") + to_string(isa);
        if (isa == Isa::scalar) {
          reference_rows.push_back({v.name, path,
                                    median_ms([&] { (void)net->run(input); }, std::max(1, a.repeats / 10)), v.mmac,
                                    nullptr, nullptr, nullptr});
          continue;
        }
        nn::Int8Network& ours = v.int8.emplace_back(std::move(net).value());
        compared.emplace_back([&ours, &input] { (void)ours.run(input); });
        v.rows.push_back(compared_rows.size());
        compared_rows.push_back({v.name, path, {}, v.mmac, nullptr, dot_kernel_counts(ours), nullptr});
      }
#if defined(SPARSEFACE_HAVE_ONEDNN)
      // oneDNN at its best (residual adds as sum post-ops), and with one
      // binary add per residual add, as our runtime runs them.
      for (bool fuse : {true, false}) {
        Result<OnednnNetwork> net = OnednnNetwork::create(theirs_model, OnednnOptions{.fuse_residual_add = fuse});
        if (!net) return net.error();
        OnednnNetwork& theirs = v.onednn.emplace_back(std::move(net).value());
        compared.emplace_back([&theirs, &input] { (void)theirs.run(input); });
        v.rows.push_back(compared_rows.size());
        compared_rows.push_back({v.name,
                                 fuse ? "onednn_int8" : "onednn_int8_binary_add",
                                 {},
                                 v.mmac,
                                 implementations(theirs),
                                 nullptr,
                                 nullptr});
      }
#endif
    }
    const std::vector<Timing> times = interleaved_medians(compared, a.repeats);
    for (std::size_t k = 0; k < compared_rows.size(); ++k) compared_rows[k].t = times[k];
#if defined(SPARSEFACE_HAVE_ONEDNN)
    // The same input through our fastest path and each oneDNN network: how
    // far apart the outputs are (with 7-bit weights oneDNN's vpmaddubsw
    // cannot saturate; its float requantisation still rounds differently).
    for (Variant& v : variants) {
      if (v.int8.empty()) continue;
      nn::Int8Network& ours = v.int8.back();
      (void)ours.run(input);
      const float quantum = ours.tensor_quant(v.model.outputs[0]).scale;
      const std::size_t first_onednn = v.rows.size() - v.onednn.size();
      for (std::size_t k = 0; k < v.onednn.size(); ++k) {
        (void)v.onednn[k].run(input);
        compared_rows[v.rows[first_onednn + k]].agreement =
            output_agreement(ours.output(0), v.onednn[k].output(0), quantum, to_string(ours.isa()));
      }
    }
#endif
    rows.insert(rows.end(), reference_rows.begin(), reference_rows.end());
    for (const Variant& v : variants)
      for (std::size_t k : v.rows) rows.push_back(compared_rows[k]);
#if defined(SPARSEFACE_HAVE_ONEDNN)
    if (a.layers) {
      for (Variant& v : variants) {
        if (v.int8.empty()) continue;
        // Against our fastest path (the last available one).
        const StepExecutor other = step_executor(v.onednn[0], input);
        const std::vector<LayerTime> layer_times = time_layers(v.model, v.int8.back(), input, other, a.repeats);
        report.layers.push_back({v.name, to_string(v.int8.back().isa()), layer_times});
      }
    }
#endif
  }
#if defined(SPARSEFACE_HAVE_ONEDNN)
  // One OpenMP thread, on the calling thread: no thread was started.
  report.onednn = {{"version", onednn_version()},
                   {"openmp_max_threads", onednn_max_threads()},
                   {"process_threads_before", threads_before},
                   {"process_threads_after", process_thread_count()}};
#endif
  nlohmann::json& torch_rows = report.torch_rows;
  torch_rows = nlohmann::json::array();
  if (!a.torch_script.empty()) {
    const std::string cmd = "/usr/bin/python3 " + a.torch_script + " --json --repeats " + std::to_string(a.repeats) +
                            (a.only.empty() ? "" : " --only " + a.only);
    FILE* pipe = popen(cmd.c_str(), "r");
    std::string out;
    char buffer[4096];
    while (pipe != nullptr && std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
    if (pipe == nullptr || pclose(pipe) != 0) return Error{ErrorCode::kIo, cmd + " failed"};
    torch_rows = nlohmann::json::parse(out, nullptr, false)["rows"];
  }
  return report;
}

std::string format_table(const NnBenchReport& report) {
  std::string out;
  char line[256];
  for (const std::string& note : report.notes) out += "note: " + note + "\n";
  for (const auto& [path, gmacs] : report.peaks.items()) {
    std::snprintf(line, sizeof line, "peak %s: %.1f GMAC/s\n", path.c_str(), gmacs.get<double>());
    out += line;
  }
  for (const Row& r : report.rows) append_row(out, r);
  for (const NnBenchLayers& l : report.layers) out += format_layer_times(l.network + ", ours int8 " + l.isa, l.times);
  if (!report.onednn.is_null()) {
    std::snprintf(line, sizeof line, "oneDNN %s, %d OpenMP thread(s); process threads %zu before, %zu after\n",
                  report.onednn["version"].get<std::string>().c_str(), report.onednn["openmp_max_threads"].get<int>(),
                  report.onednn["process_threads_before"].get<std::size_t>(),
                  report.onednn["process_threads_after"].get<std::size_t>());
    out += line;
  }
  for (const auto& r : report.torch_rows) {
    std::snprintf(line, sizeof line, "%-18s %-24s %9.3f ms %8.1f GMAC/s   cpu %9.3f ms %8.1f GMAC/s\n",
                  r["network"].get<std::string>().c_str(), r["path"].get<std::string>().c_str(), r["ms"].get<double>(),
                  r["gmac_per_s"].get<double>(), r["cpu_ms"].get<double>(),
                  r["mmac"].get<double>() / r["cpu_ms"].get<double>());
    out += line;
  }
  return out;
}

nlohmann::json to_json(const NnBenchReport& report) {
  nlohmann::json j;
  j["threads"] = 1;
  j["batch"] = 1;
  j["repeats"] = report.repeats;
  j["fuse_residual_add"] = report.fuse_residual_add;
  j["cpu"] = report.cpu;
  std::vector<std::string> isas;
  for (Isa isa : available_isas()) isas.emplace_back(to_string(isa));
  j["isas"] = isas;
  j["onednn"] = report.onednn;
  j["peak_gmacs"] = report.peaks;
  j["statistic"] =
      "median ms (wall) and cpu_ms (the thread's CPU time); gmac_per_s from wall; our SIMD int8 paths and oneDNN's "
      "rows in interleaved rounds";
  for (const Row& r : report.rows) {
    nlohmann::json row = {{"network", r.network}, {"path", r.path}, {"ms", r.t.ms},
                          {"cpu_ms", r.t.cpu_ms}, {"mmac", r.mmac}, {"gmac_per_s", r.mmac / r.t.ms}};
    if (!r.implementations.is_null()) row["implementations"] = r.implementations;
    if (!r.kernels.is_null()) row["dot_kernels"] = r.kernels;
    if (!r.agreement.is_null()) row["output_vs_ours"] = r.agreement;
    j["rows"].push_back(row);
  }
  for (const auto& r : report.torch_rows) j["rows"].push_back(r);
  if (report.with_layers) {
    j["layers"] = nlohmann::json::array();
    for (const NnBenchLayers& l : report.layers) j["layers"].push_back(layer_times_json(l.network, l.isa, l.times));
  }
  return j;
}

}  // namespace sparseface::eval
