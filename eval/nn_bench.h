// sparseface bench nn: whole networks at batch 1 on one thread, our fp32
// and int8 paths (every kernel path, 8- and 7-bit weights and activations)
// against oneDNN's int8 on the same graphs and PyTorch's engines, with the
// dot-product peaks of this core. Figures: bench/README.md.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/result.h"
#include "eval/plot.h"
#include "eval/bench_nn_layers.h"
#include "eval/bench_timing.h"

namespace sparseface::eval {

struct NnBenchOptions {
  int repeats = 20;
  std::string only;          // one network by name; empty: all
  bool layers = false;       // time each layer of our fastest path against oneDNN's
  std::string torch_script;  // empty: no PyTorch rows
  std::vector<int> weight_bits = {8, 7};
  std::vector<int> activation_bits = {8, 7};
  bool fuse_residual_add = false;  // our int8 rows with NetworkOptions::fuse_residual_add
};

struct NnBenchRow {
  std::string network, path;
  Timing t;
  double mmac = 0;
  nlohmann::json implementations;  // oneDNN rows: the kernels it chose, per primitive
  nlohmann::json kernels;          // our rows: convolutions per dot-product kernel
  nlohmann::json agreement;        // oneDNN rows: its output against our fastest path's
};

struct NnBenchLayers {
  std::string network, isa;
  std::vector<LayerTime> times;
};

struct NnBenchReport {
  std::string cpu;
  int repeats = 0;
  bool fuse_residual_add = false;
  nlohmann::json peaks;  // GMAC/s per kernel path
  std::vector<NnBenchRow> rows;
  bool with_layers = false;
  std::vector<NnBenchLayers> layers;
  nlohmann::json onednn;           // version and threads; null without libdnnl
  nlohmann::json torch_rows;       // the PyTorch script's rows, as it wrote them
  std::vector<std::string> notes;  // what this build could not run
};

// kInvalidArgument for 7-bit activations without 7-bit weights; a failing
// PyTorch script is kIo.
Result<NnBenchReport> run_nn_bench(const NnBenchOptions& options);
std::string format_table(const NnBenchReport& report);
nlohmann::json to_json(const NnBenchReport& report);
// Per network, each row's time relative to oneDNN's 8-bit int8 network (or
// without oneDNN, our fastest 8-bit int8 row).
BarChart networks_chart(const NnBenchReport& report);
// The CPU's model name, family and model, for the record.
std::string cpu_model();

}  // namespace sparseface::eval
