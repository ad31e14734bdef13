#include "apps/cmd_bench.h"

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

#include "apps/bar_chart.h"
#include "apps/bench_nn_layers.h"
#include "apps/bench_timing.h"
#include "apps/options.h"
#include "nn/int8_network.h"
#include "nn/kernels/peak.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "nn/random_resnet.h"

#if defined(SPARSEFACE_HAVE_ONEDNN)
#include "baselines/onednn/onednn_network.h"
#include "baselines/onednn/onednn_threads.h"
#endif

namespace sparseface::apps {
namespace {

struct BenchArgs {
  int repeats = 20;
  std::string only;
  bool json = false;
  bool layers = false;
  std::string torch_script;  // empty: no PyTorch figures
  std::vector<int> weight_bits = {8, 7};
  std::vector<int> activation_bits = {8, 7};
  std::string png;  // empty: no chart
};

struct Row {
  std::string network, path;
  Timing t;
  double mmac = 0;
  nlohmann::json implementations;  // oneDNN rows: the kernels it chose, per primitive
  nlohmann::json kernels;          // our rows: convolutions per dot-product kernel
  nlohmann::json agreement;        // oneDNN rows: its output against our fastest path's
};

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

void print_row(const Row& r) {
  std::string note;
  if (r.kernels.is_object())
    for (const auto& [kernel, count] : r.kernels.items()) note += " " + kernel + ":" + std::to_string(count.get<int>());
  if (r.agreement.is_object()) {
    char text[96];
    std::snprintf(text, sizeof text, " vs ours: %s, up to %.2f quanta",
                  r.agreement["identical"].get<bool>() ? "identical" : "differs", r.agreement["max_quanta"].get<double>());
    note += text;
  }
  std::printf("%-22s %-24s %9.3f ms %8.1f GMAC/s   cpu %9.3f ms %8.1f GMAC/s%s\n", r.network.c_str(), r.path.c_str(),
              r.t.ms, r.mmac / r.t.ms, r.t.cpu_ms, r.mmac / r.t.cpu_ms, note.c_str());
}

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

// One group per network: its rows (not the scalar reference's, tens of times
// off the scale) as times relative to oneDNN's int8 network with 8-bit weights
// and fused adds; without oneDNN, relative to our fastest 8-bit int8 row.
BarChart networks_chart(const std::vector<Row>& rows, const nlohmann::json& torch_rows, const std::string& cpu) {
  BarChart chart;
  chart.title = "sparseface bench nn: batch 1, one thread, " + cpu;
  chart.axis = "time relative to oneDNN int8 (8-bit weights, fused adds) of the same network; shorter is faster";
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
      if (r["network"] == spec.name) add(bar_label(r["path"].get<std::string>(), ""), r["ms"].get<double>(), BarKind::kOther);
    chart.groups.push_back(std::move(group));
  }
  return chart;
}

int run_bench(const BenchArgs& a) {
  std::vector<Row> rows;
  nlohmann::json onednn_info = nullptr;
  nlohmann::json layer_rows = nlohmann::json::array();  // --layers --json: one entry per network
#if !defined(SPARSEFACE_HAVE_ONEDNN)
  if (a.layers) std::cerr << "sparseface bench nn: --layers compares with oneDNN, and this build has no libdnnl\n";
#endif
#if defined(SPARSEFACE_HAVE_ONEDNN)
  const std::size_t threads_before = process_thread_count();
#endif
  // The dot-product peaks of this core (nn/kernels/peak.h), for the rows'
  // share of peak; on an AVX2-only CPU each of avx2-madd's three microkernels.
  nlohmann::json peaks = nlohmann::json::object();
  for (Isa isa : available_isas()) {
    if (isa == Isa::scalar) continue;
    if (Result<PeakRate> p = measure_peak(isa)) peaks[to_string(isa)] = p->gmacs;
    if (isa == Isa::avx2_madd) {
      if (Result<PeakRate> p = measure_peak_avx2_ubsw()) peaks["avx2-madd-ubsw"] = p->gmacs;
      if (Result<PeakRate> p = measure_peak_avx2_ubsw_s16()) peaks["avx2-madd-ubsw-s16"] = p->gmacs;
    }
  }
  if (!a.json)
    for (const auto& [path, gmacs] : peaks.items()) std::printf("peak %s: %.1f GMAC/s\n", path.c_str(), gmacs.get<double>());
  // 7-bit activations only with 7-bit weights: with 8-bit weights no
  // kernel gains from them (fits_ubsw_s16 needs both).
  std::vector<std::pair<int, int>> widths;
  for (int bits : a.weight_bits)
    for (int act : a.activation_bits)
      if (act == 8 || bits == 7) widths.emplace_back(bits, act);
  if (widths.empty()) {
    std::cerr << "sparseface bench nn: 7-bit activations run only with 7-bit weights (--weight-bits 7)\n";
    return kExitUsage;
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
      std::vector<std::size_t> rows;     // its entries in compared_rows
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
      if (!quantized) {
        std::cerr << "sparseface bench nn: " << quantized.error().message << "\n";
        return kExitFailure;
      }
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
        if (!fp32) {
          std::cerr << "sparseface bench nn: " << fp32.error().message << "\n";
          return kExitFailure;
        }
        reference_rows.push_back({v.name, "ours_fp32", median_ms([&] { (void)fp32->run(input); }, a.repeats), v.mmac,
                                  nullptr, nullptr, nullptr});
      }
      for (Isa isa : available_isas()) {
        if (isa == Isa::scalar && bits != 8) continue;
        Result<nn::Int8Network> net = nn::Int8Network::create(v.model, isa, nn::NetworkOptions{.activation_bits = act});
        if (!net) {
          std::cerr << "sparseface bench nn: " << net.error().message << "\n";
          return kExitFailure;
        }
        const std::string path = std::string("ours_int8_") + to_string(isa);
        if (isa == Isa::scalar) {
          reference_rows.push_back({v.name, path, median_ms([&] { (void)net->run(input); }, std::max(1, a.repeats / 10)),
                                    v.mmac, nullptr, nullptr, nullptr});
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
        if (!net) {
          std::cerr << "sparseface bench nn: " << net.error().message << "\n";
          return kExitFailure;
        }
        OnednnNetwork& theirs = v.onednn.emplace_back(std::move(net).value());
        compared.emplace_back([&theirs, &input] { (void)theirs.run(input); });
        v.rows.push_back(compared_rows.size());
        compared_rows.push_back({v.name, fuse ? "onednn_int8" : "onednn_int8_binary_add", {}, v.mmac,
                                 implementations(theirs), nullptr, nullptr});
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
    const std::size_t first_row = rows.size();
    rows.insert(rows.end(), reference_rows.begin(), reference_rows.end());
    for (const Variant& v : variants)
      for (std::size_t k : v.rows) rows.push_back(compared_rows[k]);
    if (!a.json)
      for (std::size_t i = first_row; i < rows.size(); ++i) print_row(rows[i]);
#if defined(SPARSEFACE_HAVE_ONEDNN)
    if (a.layers) {
      for (Variant& v : variants) {
        if (v.int8.empty()) continue;
        // Against our fastest path (the last available one).
        const StepExecutor other = step_executor(v.onednn[0], input);
        const std::vector<LayerTime> layer_times = time_layers(v.model, v.int8.back(), input, other, a.repeats);
        if (a.json) {
          layer_rows.push_back(layer_times_json(v.name, to_string(v.int8.back().isa()), layer_times));
        } else {
          print_layer_times(v.name + ", ours int8 " + to_string(v.int8.back().isa()), layer_times);
        }
      }
    }
#endif
  }
#if defined(SPARSEFACE_HAVE_ONEDNN)
  // One OpenMP thread, on the calling thread: no thread was started.
  onednn_info = {{"version", onednn_version()},
                 {"openmp_max_threads", onednn_max_threads()},
                 {"process_threads_before", threads_before},
                 {"process_threads_after", process_thread_count()}};
  if (!a.json)
    std::printf("oneDNN %s, %d OpenMP thread(s); process threads %zu before, %zu after\n", onednn_version().c_str(),
                onednn_max_threads(), threads_before, process_thread_count());
#endif
  nlohmann::json torch_rows = nlohmann::json::array();
  if (!a.torch_script.empty()) {
    const std::string cmd = "/usr/bin/python3 " + a.torch_script + " --json --repeats " + std::to_string(a.repeats) +
                            (a.only.empty() ? "" : " --only " + a.only);
    FILE* pipe = popen(cmd.c_str(), "r");
    std::string out;
    char buffer[4096];
    while (pipe != nullptr && std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
    if (pipe == nullptr || pclose(pipe) != 0) {
      std::cerr << "sparseface bench nn: " << cmd << " failed\n";
      return kExitFailure;
    }
    torch_rows = nlohmann::json::parse(out, nullptr, false)["rows"];
    if (!a.json)
      for (const auto& r : torch_rows)
        std::printf("%-18s %-24s %9.3f ms %8.1f GMAC/s   cpu %9.3f ms %8.1f GMAC/s\n",
                    r["network"].get<std::string>().c_str(), r["path"].get<std::string>().c_str(),
                    r["ms"].get<double>(), r["gmac_per_s"].get<double>(), r["cpu_ms"].get<double>(),
                    r["mmac"].get<double>() / r["cpu_ms"].get<double>());
  }
  if (!a.png.empty()) {
    if (Status s = write_bar_chart_png(a.png, networks_chart(rows, torch_rows, cpu_model())); !s) {
      std::cerr << "sparseface bench nn: " << a.png << ": " << s.error().message << "\n";
      return kExitFailure;
    }
    if (!a.json) std::printf("wrote %s\n", a.png.c_str());
  }
  if (a.json) {
    nlohmann::json j;
    j["threads"] = 1;
    j["batch"] = 1;
    j["repeats"] = a.repeats;
    j["cpu"] = cpu_model();
    std::vector<std::string> isas;
    for (Isa isa : available_isas()) isas.emplace_back(to_string(isa));
    j["isas"] = isas;
    j["onednn"] = onednn_info;
    j["peak_gmacs"] = peaks;
    j["statistic"] =
        "median ms (wall) and cpu_ms (the thread's CPU time); gmac_per_s from wall; our SIMD int8 paths and oneDNN's "
        "rows in interleaved rounds";
    for (const Row& r : rows) {
      nlohmann::json row = {{"network", r.network}, {"path", r.path}, {"ms", r.t.ms}, {"cpu_ms", r.t.cpu_ms},
                            {"mmac", r.mmac},       {"gmac_per_s", r.mmac / r.t.ms}};
      if (!r.implementations.is_null()) row["implementations"] = r.implementations;
      if (!r.kernels.is_null()) row["dot_kernels"] = r.kernels;
      if (!r.agreement.is_null()) row["output_vs_ours"] = r.agreement;
      j["rows"].push_back(row);
    }
    for (const auto& r : torch_rows) j["rows"].push_back(r);
    if (a.layers) j["layers"] = layer_rows;
    std::cout << j.dump(2) << "\n";
  }
  return kExitOk;
}

}  // namespace

void add_bench_command(CLI::App& app, int& exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks of the runtime (one thread, batch 1)");
  bench->require_subcommand(1);
  auto args = std::make_shared<BenchArgs>();
  CLI::App* n = bench->add_subcommand(
      "nn",
      "Whole ResNet-18 networks (the paper's DRNet 6 x 256 x 256 and FRNet 1 x 256 x 256, the shipped half-width "
      "DRNet 6 x 64 x 64) with seeded random weights: our fp32 path, our int8 path on every available kernel "
      "path and, when built with libdnnl, oneDNN's int8 path on the same graph, weights and scales; median wall and "
      "thread CPU time per inference. Pin it to one core (taskset -c 0).");
  n->add_option("--repeats", args->repeats, "Timed runs per figure (after 3 warm-up runs)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  n->add_option("--only", args->only, "One network: drnet_half_6x64, resnet18_6x256 or resnet18_1x256");
  n->add_option("--torch", args->torch_script,
                "Also run this PyTorch script (bench/torch_nn_bench.py) with /usr/bin/python3 and add its rows");
  n->add_option("--weight-bits", args->weight_bits,
                "Weight quantisations to run, each a set of rows: 8 ([-127, 127]) and 7 ([-63, 63], rows named "
                "<network>_w7; no fp32 or scalar rows)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8}));
  n->add_option("--activation-bits", args->activation_bits,
                "Activation quantisations: 8 (codes [0, 255]) and 7 ([0, 127], with 7-bit weights only, rows named "
                "<network>_w7a7; oneDNN gets the same 7-bit parameters)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8}));
  n->add_flag("--json", args->json, "Print the figures as JSON");
  n->add_option("--png", args->png,
                "Also draw the times as a bar chart (PNG) here: per network, each row relative to oneDNN's int8 "
                "network with 8-bit weights");
  n->add_flag("--layers", args->layers,
              "Also time each layer of our fastest int8 path against oneDNN's (needs libdnnl); with --json under "
              "\"layers\", one entry per network");
  n->callback([args, &exit_code] { exit_code = run_bench(*args); });
}

}  // namespace sparseface::apps
