// Speckle decoding on one core (the design budget: 0.5 ms a frame, 99th
// percentile). BM_DecodeFrames decodes 100 different simulated VGA 10-bit
// frames in turn, the scenes of PROTOCOLS.md's sensor protocol (test
// identities 4,000,000 to 4,000,099, their eval poses) at the distance in the
// argument, and reports the median and 99th percentile of the time per frame
// over all iterations, wall clock (p50_us, p99_us) and this thread's CPU time
// (cpu_p50_us, cpu_p99_us). The 100 frames (61 MB) do not fit in
// the caches, so each arrives cold, as a frame the camera's DMA just wrote
// would; the decoder's own tables stay warm, as in a capture thread that does
// nothing else. BM_DecodeSameFrame decodes one frame again and again (all
// warm: the lower bound); BM_DetectDots is detection alone, BM_DetectBackground
// detection on frames without dots (the pixel passes alone). BM_LocalSurfaceFit
// is the refinement's quadratic alone (add the neighbours, predict), at the
// neighbour counts of the 3 x 3 and the 5 x 5 tiles (its share of the far
// frames' decode time: bench/README.md, "Time per frame"). BM_SimulateFrame
// is the simulator's render of one such frame (lab cost, not the device's).
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "bench/bench_face_model.h"
#include "capture/decode/dot_detector.h"
#include "capture/decode/local_surface_fit.h"
#include "capture/decode/speckle_decoder.h"
#include "capture/dot_pattern.h"
#include "capture/sim/sensor_scene.h"
#include "capture/sim/structured_light_simulator.h"
#include "common/target_clones.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

constexpr std::uint64_t kFirstIdentity = 4'000'000;
constexpr std::uint32_t kFrames = 100;

// This thread's CPU time: on a shared machine it leaves out the time another
// process held the core (not the cache it took), so its p99 is the decoder's
// own tail, where the wall-clock p99 is also the machine's.
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

struct Fixture {
  SensorConfig config;
  std::unique_ptr<StructuredLightSimulator> sim;
  std::unique_ptr<SpeckleDecoder> decoder;
  std::vector<std::unique_ptr<IrFrame>> frames;

  explicit Fixture(double distance_mm) {
    const FaceModel& model = bench_face_model();
    sim = std::make_unique<StructuredLightSimulator>(config, make_dot_pattern(config));
    std::vector<IrFrame> plane(8);
    ProtocolRng calibration(scan_seed(0, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
    for (IrFrame& f : plane) (void)sim->render_plane(config.reference_distance_mm, calibration, f);
    decoder = std::make_unique<SpeckleDecoder>(calibrate_reference(plane, config).value());

    const FaceSynthesizer synth(model);
    for (std::uint32_t i = 0; i < kFrames; ++i) {
      const std::uint64_t s = kFirstIdentity + i;
      ProtocolRng noise(scan_seed(s, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
      auto frame = std::make_unique<IrFrame>();
      if (Status st = sim->render(sensor_scene(synth, s, distance_mm), noise, *frame); !st) {
        std::cerr << st.error().message << "\n";
        std::exit(1);
      }
      frames.push_back(std::move(frame));
    }
  }
};

Fixture& fixture(double distance_mm) {
  static std::map<double, std::unique_ptr<Fixture>> fixtures;
  auto& f = fixtures[distance_mm];
  if (!f) f = std::make_unique<Fixture>(distance_mm);
  return *f;
}

void BM_DecodeFrames(benchmark::State& state) {
  Fixture& f = fixture(static_cast<double>(state.range(0)));
  SparseFrame out{};
  std::vector<double> us, cpu_us;
  us.reserve(1 << 16);
  cpu_us.reserve(1 << 16);
  std::vector<std::vector<double>> per_frame_us(f.frames.size());
  for (std::vector<double>& t : per_frame_us)
    t.reserve((1 << 16) / f.frames.size() + 1);  // no allocation while timing, as above
  std::size_t next = 0;
  double points = 0.0;
  for (auto _ : state) {
    const std::size_t index = next;
    const IrFrame& frame = *f.frames[next];
    next = next + 1 == f.frames.size() ? 0 : next + 1;
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    if (!f.decoder->decode(frame, out)) state.SkipWithError("decode failed");
    const auto t1 = std::chrono::steady_clock::now();
    cpu_us.push_back(thread_cpu_us() - c0);
    benchmark::DoNotOptimize(out.count);
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    per_frame_us[index].push_back(us.back());
    points += out.count;
  }
  if (us.empty()) return;
  // Each frame's own median time, then the slowest of those: the tail that
  // the frames' content makes (more dots, wide refinements), without the
  // machine's interruptions, which a frame's median leaves out.
  double slowest_frame_median = 0.0;
  for (std::vector<double>& t : per_frame_us) {
    if (t.empty()) continue;
    std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
    slowest_frame_median = std::max(slowest_frame_median, t[t.size() / 2]);
  }
  std::sort(us.begin(), us.end());
  std::sort(cpu_us.begin(), cpu_us.end());
  const auto at = [](const std::vector<double>& v, double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  state.counters["p50_us"] = at(us, 0.50);
  state.counters["p99_us"] = at(us, 0.99);
  state.counters["cpu_p50_us"] = at(cpu_us, 0.50);
  state.counters["cpu_p99_us"] = at(cpu_us, 0.99);
  state.counters["slowest_frame_p50_us"] = slowest_frame_median;
  state.counters["points"] = points / static_cast<double>(us.size());
}
BENCHMARK(BM_DecodeFrames)->Arg(250)->Arg(300)->Arg(400)->Arg(500)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void BM_DecodeSameFrame(benchmark::State& state) {
  Fixture& f = fixture(static_cast<double>(state.range(0)));
  SparseFrame out{};
  for (auto _ : state) {
    if (!f.decoder->decode(*f.frames[0], out)) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(out.count);
  }
  state.counters["points"] = out.count;
}
BENCHMARK(BM_DecodeSameFrame)->Arg(300)->Unit(benchmark::kMicrosecond);

void BM_DetectDots(benchmark::State& state) {
  Fixture& f = fixture(300.0);
  DotDetector detector(f.config);
  std::vector<DetectedDot> dots(16384);
  std::size_t n = 0, next = 0;
  for (auto _ : state) {
    n = detector.detect(*f.frames[next], dots);
    next = next + 1 == f.frames.size() ? 0 : next + 1;
    benchmark::DoNotOptimize(n);
  }
  state.counters["dots"] = static_cast<double>(n);
}
BENCHMARK(BM_DetectDots)->Unit(benchmark::kMicrosecond);

// Detection on 100 frames of background alone (flat, with noise; no dots),
// in turn like BM_DecodeFrames: the pixel passes' own time, the floor under
// BM_DetectDots (what the dots add: the 3 x 3 tests where chunks fire, the
// sub-pixel centres).
void BM_DetectBackground(benchmark::State& state) {
  Fixture& f = fixture(300.0);
  DotDetector detector(f.config);
  std::vector<DetectedDot> dots(16384);
  std::vector<std::unique_ptr<IrFrame>> frames;
  std::mt19937 rng(1);
  for (int k = 0; k < 100; ++k) {
    auto fr = std::make_unique<IrFrame>(*f.frames[0]);
    for (std::uint32_t i = 0; i < fr->width * fr->height; ++i)
      fr->pixels[i] = static_cast<std::uint16_t>(60 + rng() % 8);
    frames.push_back(std::move(fr));
  }
  std::size_t n = 0, next = 0;
  for (auto _ : state) {
    n = detector.detect(*frames[next], dots);
    next = next + 1 == frames.size() ? 0 : next + 1;
    benchmark::DoNotOptimize(n);
  }
  state.counters["dots"] = static_cast<double>(n);
}
BENCHMARK(BM_DetectBackground)->Unit(benchmark::kMicrosecond);

// The simulator itself (capture/sim): one VGA frame of the sensor
// protocol's face at 300 mm rendered with its ground truth (both ray
// casters built, every dot cast, noise), the scene of identity 4,000,000.
// The lab's cost of a decoded frame (`--frame-source decoded`), not a
// device figure; it replaces the render times the simulator's tests printed.
void BM_SimulateFrame(benchmark::State& state) {
  Fixture& f = fixture(300.0);
  const FaceSynthesizer synth(bench_face_model());
  const RenderMesh scene = sensor_scene(synth, kFirstIdentity, 300.0);
  auto frame = std::make_unique<IrFrame>();
  SimTruth truth;
  ProtocolRng noise(1);
  for (auto _ : state) {
    if (!f.sim->render(scene, noise, *frame, &truth)) state.SkipWithError("render failed");
    benchmark::DoNotOptimize(frame->pixels[0]);
  }
  state.counters["triangles"] = static_cast<double>(scene.triangles.size());
}
BENCHMARK(BM_SimulateFrame)->Unit(benchmark::kMillisecond);

struct FitNeighbour {
  float du, dv, dd, inv_var, taper;  // inv_var: 1 / variance, px^-2
};

// Cloned for x86-64-v3 like the decoder that inlines the fit (its 8-lane vectors are one ymm there).
SPARSEFACE_X86_64_V3_CLONE __attribute__((noinline)) LocalSurfaceFit::Prediction fit_neighbours(
    const std::vector<FitNeighbour>& neighbours) {
  LocalSurfaceFit fit(6.0f);
  for (const FitNeighbour& n : neighbours) fit.add(n.du, n.dv, n.dd, n.inv_var, n.taper);
  return fit.predict();
}

void BM_LocalSurfaceFit(benchmark::State& state) {
  // 64 neighbourhoods of a jittered 6 px grid on a curved surface with noise,
  // fitted in turn (so that the branch predictor cannot learn one), as the
  // decoder calls it: offsets in px, 1 / variance, taper at 6 px.
  const auto neighbours = static_cast<std::size_t>(state.range(0));
  struct Neighbour {
    float du, dv, dd, inv_var, taper;
  };  // inv_var: 1 / variance, px^-2
  std::vector<std::vector<FitNeighbour>> sets(64);
  std::uint32_t seed = 12345;
  const auto uniform = [&seed] {  // a small LCG: the figures must not depend on a library's generator
    seed = seed * 1664525u + 1013904223u;
    return static_cast<float>(seed >> 8) / 16777216.0f;
  };
  const float half = 6.0f * std::sqrt(static_cast<float>(neighbours)) / 2.0f;
  for (auto& set : sets) {
    for (std::size_t k = 0; k < neighbours; ++k) {
      const float du = (2.0f * uniform() - 1.0f) * half, dv = (2.0f * uniform() - 1.0f) * half;
      const float sigma = 0.05f + 0.2f * uniform();
      const float dd = 0.02f * du - 0.01f * dv + 4e-4f * du * du + 3e-4f * dv * dv + sigma * (uniform() - 0.5f);
      set.push_back({du, dv, dd, 1.0f / (sigma * sigma), 1.0f / (1.0f + (du * du + dv * dv) / 36.0f)});
    }
  }
  std::size_t next = 0;
  for (auto _ : state) {
    const LocalSurfaceFit::Prediction p = fit_neighbours(sets[next]);
    benchmark::DoNotOptimize(p);
    next = (next + 1) & 63;
  }
}
BENCHMARK(BM_LocalSurfaceFit)->Arg(30)->Arg(85)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace sparseface

BENCHMARK_MAIN();
