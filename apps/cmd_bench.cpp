#include "apps/cmd_bench.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/options.h"
#include "eval/nn_bench.h"

namespace sparseface::apps {
namespace {

struct BenchArgs {
  eval::NnBenchOptions nn;
  bool json = false;
  std::string png;  // empty: no chart
};

int run_bench(const BenchArgs& a) {
  Result<eval::NnBenchReport> report = eval::run_nn_bench(a.nn);
  if (!report) {
    std::cerr << "sparseface bench nn: " << report.error().message << "\n";
    return report.error().code == ErrorCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  if (a.json) {
    std::cout << eval::to_json(*report).dump(2) << "\n";
  } else {
    std::cout << eval::format_table(*report);
  }
  if (!a.png.empty()) {
    if (Status s = eval::write_png(a.png, eval::networks_chart(*report)); !s) {
      std::cerr << "sparseface bench nn: " << a.png << ": " << s.error().message << "\n";
      return kExitFailure;
    }
    if (!a.json) std::printf("wrote %s\n", a.png.c_str());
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
  n->add_option("--repeats", args->nn.repeats, "Timed runs per figure (after 3 warm-up runs)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  n->add_option("--only", args->nn.only, "One network: drnet_half_6x64, resnet18_6x256 or resnet18_1x256");
  n->add_option("--torch", args->nn.torch_script,
                "Also run this PyTorch script (bench/torch_nn_bench.py) with /usr/bin/python3 and add its rows");
  n->add_option("--weight-bits", args->nn.weight_bits,
                "Weight quantisations to run, each a set of rows: 8 ([-127, 127]) and 7 ([-63, 63], rows named "
                "<network>_w7; no fp32 or scalar rows)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8}));
  n->add_option("--activation-bits", args->nn.activation_bits,
                "Activation quantisations: 8 (codes [0, 255]) and 7 ([0, 127], with 7-bit weights only, rows named "
                "<network>_w7a7; oneDNN gets the same 7-bit parameters)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8}));
  n->add_flag("--fuse-residual-add", args->nn.fuse_residual_add,
              "Run our int8 networks with each residual add fused into its convolution's output stage "
              "(NetworkOptions::fuse_residual_add; off by default, nn/README.md)");
  n->add_flag("--json", args->json, "Print the figures as JSON");
  n->add_option("--png", args->png,
                "Also draw the times as a bar chart (PNG) here: per network, each row relative to oneDNN's int8 "
                "network with 8-bit weights");
  n->add_flag("--layers", args->nn.layers,
              "Also time each layer of our fastest int8 path against oneDNN's (needs libdnnl); with --json under "
              "\"layers\", one entry per network");
  n->callback([args, &exit_code] { exit_code = run_bench(*args); });
}

}  // namespace sparseface::apps
