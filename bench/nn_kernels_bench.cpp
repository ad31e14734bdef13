// int8 convolution kernels on the ResNet-18 layer shapes, one core, batch 1:
// GMAC/s per layer and path, and the same as a share of the path's measured
// dot-product peak (nn/kernels/peak.h: 12 independent vpdpbusd/sdot chains,
// vpmaddwd + vpaddd for avx2-madd, vpmaddubsw + vpmaddwd + vpaddd for its
// ubsw kernel and oneDNN's AVX2 one),
// which runs first and is printed in the context. With Debian's libdnnl-dev
// the same layers (same tensors and scales) also run on oneDNN's int8
// convolution (its preferred blocked layouts, reorders outside the timed
// loop, one thread), labelled with the implementation oneDNN chose and the
// largest output difference from our kernel. DRNet and FRNet are
// ResNet-18s on 256 x 256 inputs (6 and 1 channels); the shipped sizes are
// 96 x 96 ones. The scalar reference runs on the 96 x 96 shapes only. The
// -w7 rows rerun the layers with weights in [-63, 63] (7-bit
// quantisation): avx2-madd on its vpmaddubsw kernel, oneDNN on the same
// weights (exact then too); the label names our kernel.
//
//   taskset -c 1 build/<dir>/bench/nn_kernels_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "nn/kernels/conv.h"
#include "nn/kernels/elementwise.h"
#include "nn/kernels/isa.h"
#include "nn/kernels/peak.h"
#include "tests/nn/kernels/conv_cases.h"

#if defined(SPARSEFACE_HAVE_DNNL)
#include <oneapi/dnnl/dnnl.hpp>
#endif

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
      layers.push_back(
          {s + "3x3s2_" + std::to_string(c) + "to" + std::to_string(2 * c), conv_shape(hw, hw, c, 2 * c, 3, 2, 1)});
      layers.push_back(
          {s + "1x1s2_" + std::to_string(c) + "to" + std::to_string(2 * c), conv_shape(hw, hw, c, 2 * c, 1, 2, 0)});
      hw /= 2;
      c *= 2;
    }
    layers.push_back({s + "3x3_" + std::to_string(c), conv_shape(hw, hw, c, c, 3, 1, 1)});
  }
  return layers;
}

std::map<Isa, double> g_peak_gmacs;
double g_peak_ubsw_gmacs = 0.0;      // avx2-madd's vpmaddubsw kernel
double g_peak_ubsw_s16_gmacs = 0.0;  // its two-vpmaddubsw-in-s16 kernel

// Weights in [-63, 63] (7-bit quantisation), or weight_limit 0: the full
// int8 range of make_conv_case; input_max 127: 7-bit activations (codes and
// zero point halved), promised to pack_conv.
testing::ConvCase bench_case(const ConvShape& shape, int weight_limit, int input_max = 255) {
  testing::ConvCase c = testing::make_conv_case(shape, 42);
  if (weight_limit > 0) testing::redraw_weights(c, weight_limit, 43);
  if (input_max < 255) {
    for (auto& x : c.input) x = std::uint8_t(x * input_max / 255);
    c.input_zero_point = c.input_zero_point * input_max / 255;
    c.input_max = input_max;
  }
  return c;
}

void bm_conv(benchmark::State& state, Isa isa, ConvShape shape, int weight_limit, int input_max) {
  const testing::ConvCase c = bench_case(shape, weight_limit, input_max);
  auto packed = pack_conv(isa, c.shape, c.weights, c.bias, c.input_zero_point, c.requant, c.input_max);
  if (!packed) {
    state.SkipWithError(packed.error().message.c_str());
    return;
  }
  state.SetLabel(to_string(packed->dot_kernel()));
  std::vector<std::uint8_t> out(shape.output_size());
  std::vector<std::byte> scratch(packed->scratch_bytes());
  for (auto _ : state) {
    conv_u8(*packed, c.input.data(), out.data(), scratch.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double gmac = double(shape.macs()) * 1e-9;
  state.counters["GMAC/s"] = benchmark::Counter(gmac, benchmark::Counter::kIsIterationInvariantRate);
  // The ubsw kernels against their own instruction mixes' peaks.
  const double peak = packed->dot_kernel() == DotKernel::ubsw       ? g_peak_ubsw_gmacs
                      : packed->dot_kernel() == DotKernel::ubsw_s16 ? g_peak_ubsw_s16_gmacs
                      : g_peak_gmacs.count(isa)                     ? g_peak_gmacs[isa]
                                                                    : 0.0;
  if (peak > 0.0) {
    state.counters["of_peak"] = benchmark::Counter(gmac / peak, benchmark::Counter::kIsIterationInvariantRate);
  }
  state.counters["MMAC"] = double(shape.macs()) * 1e-6;
}

#if defined(SPARSEFACE_HAVE_DNNL)
void bm_onednn(benchmark::State& state, ConvShape shape, int weight_limit) {
  using dnnl::memory;
  using dt = memory::data_type;
  using tag = memory::format_tag;
  const testing::ConvCase c = bench_case(shape, weight_limit);
  const ConvShape& s = c.shape;
  try {
    dnnl::engine eng(dnnl::engine::kind::cpu, 0);
    dnnl::stream strm(eng);
    const memory::dims src_dims{1, s.in_c, s.in_h, s.in_w}, wei_dims{s.out_c, s.in_c, s.kernel_h, s.kernel_w},
        bias_dims{s.out_c}, dst_dims{1, s.out_c, s.out_h(), s.out_w()};
    const memory::dims strides{s.stride_h, s.stride_w}, dilation{s.dilation_h - 1, s.dilation_w - 1},
        pad_l{s.pad_top, s.pad_left}, pad_r{s.pad_bottom, s.pad_right};
    const dnnl::convolution_forward::desc desc(
        dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
        memory::desc(src_dims, dt::u8, tag::any), memory::desc(wei_dims, dt::s8, tag::any),
        memory::desc(bias_dims, dt::s32, tag::x), memory::desc(dst_dims, dt::u8, tag::any), strides, dilation, pad_l,
        pad_r);
    dnnl::primitive_attr attr;
    std::vector<float> scales;
    for (const QuantizedMultiplier& q : c.requant.channels) {
      scales.push_back(float(double(q.multiplier) * std::exp2(q.shift - 31)));
    }
    attr.set_output_scales(1 << 1, scales);
    attr.set_zero_points(DNNL_ARG_SRC, 0, {c.input_zero_point});
    attr.set_zero_points(DNNL_ARG_DST, 0, {c.requant.output_zero_point});
    // Our clamp to [out_min, out_max] (fused ReLU when out_min = zp), before
    // oneDNN adds the destination zero point.
    dnnl::post_ops ops;
    ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_clip, float(c.requant.output_min - c.requant.output_zero_point),
                       float(c.requant.output_max - c.requant.output_zero_point));
    attr.set_post_ops(ops);
    const dnnl::convolution_forward::primitive_desc pd(desc, attr, eng);
    memory user_src({src_dims, dt::u8, tag::nhwc}, eng, const_cast<std::uint8_t*>(c.input.data()));
    memory user_wei({wei_dims, dt::s8, tag::ohwi}, eng, const_cast<std::int8_t*>(c.weights.data()));
    memory bias(pd.bias_desc(), eng, const_cast<std::int32_t*>(c.bias.data()));
    memory src(pd.src_desc(), eng), wei(pd.weights_desc(), eng), dst(pd.dst_desc(), eng);
    dnnl::reorder(user_src, src).execute(strm, user_src, src);
    dnnl::reorder(user_wei, wei).execute(strm, user_wei, wei);
    strm.wait();
    dnnl::convolution_forward conv(pd);
    const std::unordered_map<int, memory> args{
        {DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, wei}, {DNNL_ARG_BIAS, bias}, {DNNL_ARG_DST, dst}};
    for (auto _ : state) {
      conv.execute(strm, args);
      strm.wait();
    }
    // The same work: oneDNN's output against ours (its rounding differs).
    std::vector<std::uint8_t> theirs(s.output_size()), ours(s.output_size());
    memory user_dst({dst_dims, dt::u8, tag::nhwc}, eng, theirs.data());
    dnnl::reorder(dst, user_dst).execute(strm, dst, user_dst);
    strm.wait();
    auto packed = pack_conv(detect_isa(), s, c.weights, c.bias, c.input_zero_point, c.requant).value();
    std::vector<std::byte> scratch(packed.scratch_bytes());
    conv_u8(packed, c.input.data(), ours.data(), scratch.data());
    int max_diff = 0;
    for (std::size_t i = 0; i < ours.size(); ++i) max_diff = std::max(max_diff, std::abs(int(ours[i]) - theirs[i]));
    state.SetLabel(pd.impl_info_str());
    state.counters["max_diff"] = max_diff;
  } catch (const dnnl::error& e) {
    state.SkipWithError(e.what());
    return;
  }
  const double gmac = double(shape.macs()) * 1e-9;
  state.counters["GMAC/s"] = benchmark::Counter(gmac, benchmark::Counter::kIsIterationInvariantRate);
  // oneDNN's AVX2 int8 kernels issue vpmaddubsw + vpmaddwd + vpaddd: the ubsw peak there.
  const double peak = g_peak_gmacs.count(Isa::avx512_vnni) ? g_peak_gmacs[Isa::avx512_vnni] : g_peak_ubsw_gmacs;
  if (peak > 0.0) {
    state.counters["of_peak"] = benchmark::Counter(gmac / peak, benchmark::Counter::kIsIterationInvariantRate);
  }
  state.counters["MMAC"] = double(shape.macs()) * 1e-6;
}
#endif

// The residual add (TFLite quantized add, in place as the runtime runs it)
// and the float input's quantisation over `count` elements: bytes per second
// of output, and nanoseconds per element.
void bm_add(benchmark::State& state, Isa isa, std::size_t count) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> a(count), b(count);
  for (auto& v : a) v = std::uint8_t(rng());
  for (auto& v : b) v = std::uint8_t(rng());
  const AddParams p = make_add_params(0.031, 12, 0.047, 140, 0.06, 3, true).value();
  for (auto _ : state) {
    add_u8(isa, p, a.data(), b.data(), a.data(), count);
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(count));
  state.counters["ns_per_element"] =
      benchmark::Counter(double(count), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Max pooling 3x3 stride 2 pad 1 (the stem's) on size x size x channels,
// and global average pooling of pixels x channels: bytes per second of input.
void bm_maxpool(benchmark::State& state, Isa isa, int size, int channels) {
  PoolShape s;
  s.in_h = s.in_w = size;
  s.channels = channels;
  s.kernel_h = s.kernel_w = 3;
  s.stride_h = s.stride_w = 2;
  s.pad_top = s.pad_left = s.pad_bottom = s.pad_right = 1;
  std::mt19937 rng(9);
  std::vector<std::uint8_t> in(std::size_t(size) * size * channels);
  for (auto& v : in) v = std::uint8_t(rng());
  std::vector<std::uint8_t> out(std::size_t(s.out_h()) * s.out_w() * channels);
  for (auto _ : state) {
    maxpool_u8(isa, s, in.data(), out.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(in.size()));
}

void bm_avgpool(benchmark::State& state, Isa isa, int pixels, int channels) {
  const AvgPoolParams p = make_global_avgpool_params(pixels, channels, 0.05, 3, 0.04, 9).value();
  std::mt19937 rng(10);
  std::vector<std::uint8_t> in(std::size_t(pixels) * channels);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(channels));
  for (auto& v : in) v = std::uint8_t(rng());
  for (auto _ : state) {
    global_avgpool_u8(isa, p, in.data(), out.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(in.size()));
}

void bm_quantize(benchmark::State& state, Isa isa, std::size_t count) {
  std::mt19937 rng(8);
  std::normal_distribution<float> value(0.0f, 1.0f);
  std::vector<float> x(count);
  for (float& v : x) v = value(rng);
  std::vector<std::uint8_t> out(count);
  for (auto _ : state) {
    quantize_u8(isa, 40.0f, 128.0f, x.data(), out.data(), count);
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(count));
  state.counters["ns_per_element"] =
      benchmark::Counter(double(count), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

enum class PeakLoop { isa, avx512_ymm, avx2_ubsw, avx2_ubsw_s16 };

void bm_peak(benchmark::State& state, Isa isa, PeakLoop loop) {
  double gmacs = 0.0;
  for (auto _ : state) {
    auto p = loop == PeakLoop::avx512_ymm      ? measure_peak_avx512_ymm(120'000'000, 1)
             : loop == PeakLoop::avx2_ubsw     ? measure_peak_avx2_ubsw(120'000'000, 1)
             : loop == PeakLoop::avx2_ubsw_s16 ? measure_peak_avx2_ubsw_s16(60'000'000, 1)
                                               : measure_peak(isa, 120'000'000, 1);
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
  // One thread for oneDNN's OpenMP runtime, set before it starts.
  setenv("OMP_NUM_THREADS", "1", 0);
  for (Isa isa : available_isas()) {
    if (isa == Isa::scalar) continue;
    if (auto p = measure_peak(isa)) {
      g_peak_gmacs[isa] = p->gmacs;
      benchmark::AddCustomContext(std::string("peak_gmacs_") + to_string(isa), std::to_string(p->gmacs));
      benchmark::RegisterBenchmark((std::string("peak/") + to_string(isa)).c_str(), bm_peak, isa, PeakLoop::isa)
          ->Iterations(5)
          ->Unit(benchmark::kMillisecond);
    }
  }
  if (isa_available(Isa::avx2_madd)) {
    if (auto p = measure_peak_avx2_ubsw()) {
      g_peak_ubsw_gmacs = p->gmacs;
      benchmark::AddCustomContext("peak_gmacs_avx2-madd-ubsw", std::to_string(p->gmacs));
    }
    benchmark::RegisterBenchmark("peak/avx2-madd-ubsw", bm_peak, Isa::avx2_madd, PeakLoop::avx2_ubsw)
        ->Iterations(5)
        ->Unit(benchmark::kMillisecond);
    if (auto p = measure_peak_avx2_ubsw_s16()) {
      g_peak_ubsw_s16_gmacs = p->gmacs;
      benchmark::AddCustomContext("peak_gmacs_avx2-madd-ubsw-s16", std::to_string(p->gmacs));
    }
    benchmark::RegisterBenchmark("peak/avx2-madd-ubsw-s16", bm_peak, Isa::avx2_madd, PeakLoop::avx2_ubsw_s16)
        ->Iterations(5)
        ->Unit(benchmark::kMillisecond);
  }
  if (isa_available(Isa::avx512_vnni)) {
    if (auto p = measure_peak_avx512_ymm()) {
      benchmark::AddCustomContext("peak_gmacs_avx512_ymm", std::to_string(p->gmacs));
    }
    benchmark::RegisterBenchmark("peak/avx512_ymm", bm_peak, Isa::avx512_vnni, PeakLoop::avx512_ymm)
        ->Iterations(5)
        ->Unit(benchmark::kMillisecond);
  }
  std::vector<Layer> layers = resnet18_layers(256, 64);
  for (const Layer& l : resnet18_layers(96, 64)) layers.push_back(l);
  for (const Layer& l : resnet18_layers(96, 32)) layers.push_back(l);
  for (Isa isa : available_isas()) {
    for (const Layer& l : layers) {
      if (isa == Isa::scalar && l.name.rfind("r96/", 0) != 0) continue;
      benchmark::RegisterBenchmark(("conv/" + std::string(to_string(isa)) + "/" + l.name).c_str(), bm_conv, isa,
                                   l.shape, 0, 255)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  // 7-bit weights ([-63, 63]): avx2-madd's vpmaddubsw kernel (and oneDNN on
  // the same weights below), on every layer.
  if (isa_available(Isa::avx2_madd)) {
    for (const Layer& l : layers) {
      benchmark::RegisterBenchmark(("conv/avx2-madd-w7/" + l.name).c_str(), bm_conv, Isa::avx2_madd, l.shape, 63, 255)
          ->Unit(benchmark::kMicrosecond);
    }
    // And 7-bit activations: the ubsw_s16 kernel.
    for (const Layer& l : layers) {
      benchmark::RegisterBenchmark(("conv/avx2-madd-w7a7/" + l.name).c_str(), bm_conv, Isa::avx2_madd, l.shape, 63, 127)
          ->Unit(benchmark::kMicrosecond);
    }
  }
#if defined(SPARSEFACE_HAVE_DNNL)
  for (const Layer& l : layers) {
    benchmark::RegisterBenchmark(("conv/onednn/" + l.name).c_str(), bm_onednn, l.shape, 0)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("conv/onednn-w7/" + l.name).c_str(), bm_onednn, l.shape, 63)
        ->Unit(benchmark::kMicrosecond);
  }
#endif
  // ResNet-18's residual adds at 256 x 256 (64 x 64 x 64) and DRNet's first
  // (16 x 16 x 32); its 6 x 64 x 64 and FRNet's 1 x 256 x 256 inputs.
  for (Isa isa : available_isas()) {
    for (std::size_t n : {std::size_t{64 * 64 * 64}, std::size_t{16 * 16 * 32}}) {
      benchmark::RegisterBenchmark(("add/" + std::string(to_string(isa)) + "/" + std::to_string(n)).c_str(), bm_add,
                                   isa, n)
          ->Unit(benchmark::kMicrosecond);
    }
    // The pools of ResNet-18 at 256 x 256 (128 x 128 x 64, 8 x 8 x 512) and
    // of the shipped DRNet (32 x 32 x 32, 2 x 2 x 256).
    for (auto [size, channels] : {std::pair{128, 64}, std::pair{32, 32}}) {
      benchmark::RegisterBenchmark(("maxpool/" + std::string(to_string(isa)) + "/" + std::to_string(size) + "x" +
                                    std::to_string(size) + "x" + std::to_string(channels))
                                       .c_str(),
                                   bm_maxpool, isa, size, channels)
          ->Unit(benchmark::kMicrosecond);
    }
    for (auto [pixels, channels] : {std::pair{64, 512}, std::pair{4, 256}}) {
      benchmark::RegisterBenchmark(
          ("avgpool/" + std::string(to_string(isa)) + "/" + std::to_string(pixels) + "x" + std::to_string(channels))
              .c_str(),
          bm_avgpool, isa, pixels, channels)
          ->Unit(benchmark::kMicrosecond);
    }
    for (std::size_t n : {std::size_t{6 * 64 * 64}, std::size_t{256 * 256}}) {
      benchmark::RegisterBenchmark(("quantize/" + std::string(to_string(isa)) + "/" + std::to_string(n)).c_str(),
                                   bm_quantize, isa, n)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
