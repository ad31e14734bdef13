// int8 convolution kernels on the ResNet-18 layer shapes, one core, batch 1:
// GMAC/s per layer and path, and the same as a share of the path's measured
// dot-product peak (nn/kernels/peak.h: 12 independent vpdpbusd/sdot chains),
// which runs first and is printed in the context. DRNet and FRNet are
// ResNet-18s on 256 x 256 inputs (6 and 1 channels); the shipped sizes are
// 96 x 96 ones. The scalar reference runs on the 96 x 96 shapes only.
//
//   taskset -c 1 build/<dir>/bench/nn_kernels_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "nn/kernels/conv.h"
#include "nn/kernels/isa.h"
#include "nn/kernels/peak.h"
#include "tests/nn/kernels/conv_cases.h"

namespace sparseface {
namespace {

struct Layer {
  std::string name;
  ConvShape shape;
};

// ResNet-18's distinct convolutions for an input of `size` (stem 7x7 s2 on
// 6 or 1 channels, max pool /2, four stages of 3x3 with 1x1 stride-2
// downsamples), at `width` channels in the first stage.
std::vector<Layer> resnet18_layers(int size, int width) {
  using testing::conv_shape;
  const std::string r = "r" + std::to_string(size) + (width == 64 ? "" : "w" + std::to_string(width)) + "/";
  std::vector<Layer> layers = {
      {r + "stem7x7_6ch", conv_shape(size, size, 6, width, 7, 2, 3)},
      {r + "stem7x7_1ch", conv_shape(size, size, 1, width, 7, 2, 3)},
  };
  int hw = size / 4, c = width;
  for (int stage = 1; stage <= 4; ++stage) {
    const std::string s = r + "l" + std::to_string(stage) + "_";
    if (stage > 1) {
      layers.push_back({s + "3x3s2_" + std::to_string(c) + "to" + std::to_string(2 * c),
                        conv_shape(hw, hw, c, 2 * c, 3, 2, 1)});
      layers.push_back({s + "1x1s2_" + std::to_string(c) + "to" + std::to_string(2 * c),
                        conv_shape(hw, hw, c, 2 * c, 1, 2, 0)});
      hw /= 2;
      c *= 2;
    }
    layers.push_back({s + "3x3_" + std::to_string(c), conv_shape(hw, hw, c, c, 3, 1, 1)});
  }
  return layers;
}

std::map<Isa, double> g_peak_gmacs;

void bm_conv(benchmark::State& state, Isa isa, ConvShape shape) {
  const testing::ConvCase c = testing::make_conv_case(shape, 42);
  auto packed = pack_conv(isa, c.shape, c.weights, c.bias, c.input_zero_point, c.requant);
  if (!packed) {
    state.SkipWithError(packed.error().message.c_str());
    return;
  }
  std::vector<std::uint8_t> out(shape.output_size());
  std::vector<std::byte> scratch(packed->scratch_bytes());
  for (auto _ : state) {
    conv_u8(*packed, c.input.data(), out.data(), scratch.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double gmac = double(shape.macs()) * 1e-9;
  state.counters["GMAC/s"] = benchmark::Counter(gmac, benchmark::Counter::kIsIterationInvariantRate);
  if (auto peak = g_peak_gmacs.find(isa); peak != g_peak_gmacs.end()) {
    state.counters["of_peak"] =
        benchmark::Counter(gmac / peak->second, benchmark::Counter::kIsIterationInvariantRate);
  }
  state.counters["MMAC"] = double(shape.macs()) * 1e-6;
}

void bm_peak(benchmark::State& state, Isa isa, bool ymm) {
  double gmacs = 0.0;
  for (auto _ : state) {
    auto p = ymm ? measure_peak_avx512_ymm(120'000'000, 1) : measure_peak(isa, 120'000'000, 1);
    if (!p) {
      state.SkipWithError(p.error().message.c_str());
      return;
    }
    gmacs = std::max(gmacs, p->gmacs);
  }
  state.counters["GMAC/s"] = gmacs;
}

}  // namespace
}  // namespace sparseface

int main(int argc, char** argv) {
  using namespace sparseface;
  for (Isa isa : available_isas()) {
    if (isa == Isa::scalar) continue;
    if (auto p = measure_peak(isa)) {
      g_peak_gmacs[isa] = p->gmacs;
      benchmark::AddCustomContext(std::string("peak_gmacs_") + to_string(isa), std::to_string(p->gmacs));
      benchmark::RegisterBenchmark((std::string("peak/") + to_string(isa)).c_str(), bm_peak, isa, false)
          ->Iterations(5)->Unit(benchmark::kMillisecond);
    }
  }
  if (isa_available(Isa::avx512_vnni)) {
    if (auto p = measure_peak_avx512_ymm()) {
      benchmark::AddCustomContext("peak_gmacs_avx512_ymm", std::to_string(p->gmacs));
    }
    benchmark::RegisterBenchmark("peak/avx512_ymm", bm_peak, Isa::avx512_vnni, true)
        ->Iterations(5)->Unit(benchmark::kMillisecond);
  }
  std::vector<Layer> layers = resnet18_layers(256, 64);
  for (const Layer& l : resnet18_layers(96, 64)) layers.push_back(l);
  for (const Layer& l : resnet18_layers(96, 32)) layers.push_back(l);
  for (Isa isa : available_isas()) {
    for (const Layer& l : layers) {
      if (isa == Isa::scalar && l.name.rfind("r96/", 0) != 0) continue;
      benchmark::RegisterBenchmark(("conv/" + std::string(to_string(isa)) + "/" + l.name).c_str(), bm_conv, isa,
                                   l.shape)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
