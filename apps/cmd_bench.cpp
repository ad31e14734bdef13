#include "apps/cmd_bench.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/options.h"
#include "nn/int8_network.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "nn/random_resnet.h"

namespace sparseface::apps {
namespace {

struct BenchArgs {
  int repeats = 20;
  std::string only;
  bool json = false;
  std::string torch_script;  // empty: no PyTorch figures
};

struct Timing {
  double ms = 0, cpu_ms = 0;
};

struct Row {
  std::string network, path;
  Timing t;
  double mmac = 0;
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Medians of wall time and of this thread's CPU time over `repeats` runs
// after 3 warm-up runs. On a shared machine the CPU time leaves out the
// time other processes held the core.
template <typename Run>
Timing median_ms(Run&& run, int repeats) {
  for (int i = 0; i < 3; ++i) run();
  std::vector<double> wall, cpu;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    run();
    cpu.push_back(thread_cpu_ms() - c0);
    wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(wall.begin(), wall.end());
  std::sort(cpu.begin(), cpu.end());
  return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

int run_bench(const BenchArgs& a) {
  std::vector<Row> rows;
  for (const nn::ResNetSpec& spec : nn::benchmark_networks()) {
    if (!a.only.empty() && spec.name != a.only) continue;
    nn::Model model = nn::resnet18(spec);
    const std::vector<float> input = nn::random_input(model.tensors[0], 7);
    Result<nn::QuantParams> q = nn::calibrate(model, input, nn::CalibrationOptions{});
    if (!q) {
      std::cerr << "sparseface bench nn: " << q.error().message << "\n";
      return kExitFailure;
    }
    model.quant = *q;
    const double mmac = static_cast<double>(nn::multiply_accumulates(model)) / 1e6;
    Result<nn::Network> fp32 = nn::Network::create(model);
    if (!fp32) {
      std::cerr << "sparseface bench nn: " << fp32.error().message << "\n";
      return kExitFailure;
    }
    rows.push_back({spec.name, "ours_fp32", median_ms([&] { (void)fp32->run(input); }, a.repeats), mmac});
    for (Isa isa : available_isas()) {
      Result<nn::Int8Network> int8 = nn::Int8Network::create(model, isa);
      if (!int8) {
        std::cerr << "sparseface bench nn: " << int8.error().message << "\n";
        return kExitFailure;
      }
      // The scalar reference is slow by design: fewer runs.
      const int repeats = isa == Isa::scalar ? std::max(1, a.repeats / 10) : a.repeats;
      rows.push_back({spec.name, std::string("ours_int8_") + to_string(isa),
                      median_ms([&] { (void)int8->run(input); }, repeats), mmac});
    }
    if (!a.json)
      for (std::size_t i = rows.size() - 1 - available_isas().size(); i < rows.size(); ++i)
        std::printf("%-18s %-22s %9.3f ms %8.1f GMAC/s   cpu %9.3f ms %8.1f GMAC/s\n", rows[i].network.c_str(),
                    rows[i].path.c_str(), rows[i].t.ms, rows[i].mmac / rows[i].t.ms, rows[i].t.cpu_ms,
                    rows[i].mmac / rows[i].t.cpu_ms);
  }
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
        std::printf("%-18s %-22s %9.3f ms %8.1f GMAC/s   cpu %9.3f ms %8.1f GMAC/s\n",
                    r["network"].get<std::string>().c_str(), r["path"].get<std::string>().c_str(),
                    r["ms"].get<double>(), r["gmac_per_s"].get<double>(), r["cpu_ms"].get<double>(),
                    r["mmac"].get<double>() / r["cpu_ms"].get<double>());
  }
  if (a.json) {
    nlohmann::json j;
    j["threads"] = 1;
    j["batch"] = 1;
    j["repeats"] = a.repeats;
    j["statistic"] = "median ms (wall) and cpu_ms (the thread's CPU time); gmac_per_s from wall";
    for (const Row& r : rows)
      j["rows"].push_back({{"network", r.network}, {"path", r.path}, {"ms", r.t.ms}, {"cpu_ms", r.t.cpu_ms},
                           {"mmac", r.mmac}, {"gmac_per_s", r.mmac / r.t.ms}});
    for (const auto& r : torch_rows) j["rows"].push_back(r);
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
      "DRNet 6 x 64 x 64) with seeded random weights: our fp32 path and our int8 path on every available kernel "
      "path; median wall and thread CPU time per inference. Pin it to one core (taskset -c 0).");
  n->add_option("--repeats", args->repeats, "Timed runs per figure (after 3 warm-up runs)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  n->add_option("--only", args->only, "One network: drnet_half_6x64, resnet18_6x256 or resnet18_1x256");
  n->add_option("--torch", args->torch_script,
                "Also run this PyTorch script (bench/torch_nn_bench.py) with /usr/bin/python3 and add its rows");
  n->add_flag("--json", args->json, "Print the figures as JSON");
  n->callback([args, &exit_code] { exit_code = run_bench(*args); });
}

}  // namespace sparseface::apps
