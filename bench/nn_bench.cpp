// Whole networks at batch 1 on one thread: our fp32 path and our int8 path
// on every available kernel path, for the networks of nn/random_resnet.h. Each
// benchmark reports GMAC/s (multiply-accumulates of convs and fc layers per
// second). Run with taskset -c 0; SPARSEFACE_NN_ISA does not matter here
// (every available Isa is registered by name).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>

#include "nn/random_resnet.h"
#include "nn/int8_network.h"
#include "nn/network.h"

namespace sparseface::nn::bench {
namespace {

struct Prepared {
  Model model;
  std::vector<float> input;
};

// Built and calibrated once per network, on first use.
const Prepared& prepared(const ResNetSpec& spec) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[spec.name];
  if (!slot) {
    slot = std::make_unique<Prepared>();
    slot->model = resnet18(spec);
    slot->input = random_input(slot->model.tensors[0], 7);
    Result<QuantParams> q = calibrate(slot->model, slot->input, CalibrationOptions{});
    if (!q) {
      std::cerr << spec.name << ": " << q.error().message << "\n";
      std::exit(1);
    }
    slot->model.quant = *q;
  }
  return *slot;
}

void report(benchmark::State& state, const Model& model) {
  const double macs = static_cast<double>(multiply_accumulates(model));
  state.counters["GMAC/s"] = benchmark::Counter(macs / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MMAC"] = macs / 1e6;
}

void BM_Fp32(benchmark::State& state, ResNetSpec spec) {
  const Prepared& p = prepared(spec);
  Result<Network> net = Network::create(p.model);
  if (!net) {
    state.SkipWithError(net.error().message.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(net->run(p.input));
  report(state, p.model);
}

void BM_Int8(benchmark::State& state, ResNetSpec spec, Isa isa) {
  const Prepared& p = prepared(spec);
  Result<Int8Network> net = Int8Network::create(p.model, isa);
  if (!net) {
    state.SkipWithError(net.error().message.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(net->run(p.input));
  report(state, p.model);
}

}  // namespace
}  // namespace sparseface::nn::bench

int main(int argc, char** argv) {
  using namespace sparseface;
  using namespace sparseface::nn;
  using namespace sparseface::nn::bench;
  for (const ResNetSpec& spec : benchmark_networks()) {
    benchmark::RegisterBenchmark(("BM_Fp32/" + spec.name).c_str(), BM_Fp32, spec)->Unit(benchmark::kMillisecond);
    for (Isa isa : available_isas())
      benchmark::RegisterBenchmark(("BM_Int8/" + spec.name + "/" + to_string(isa)).c_str(), BM_Int8, spec, isa)
          ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
