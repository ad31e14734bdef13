// Speckle decoding of one simulated VGA IR frame on one core: a face at
// 300 mm (test identity 4,000,000 at the eval's pose), the design budget is
// 0.5 ms (p99; `sparseface eval sensor` reports the p99 over 100 frames per
// distance). The frame is rendered once; only decode() is timed.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>
#include <memory>

#include "capture/decode/dot_detector.h"
#include "capture/decode/speckle_decoder.h"
#include "capture/dot_pattern.h"
#include "capture/sim/structured_light_simulator.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

struct Fixture {
  SensorConfig config;
  std::unique_ptr<StructuredLightSimulator> sim;
  std::unique_ptr<SpeckleDecoder> decoder;
  std::unique_ptr<IrFrame> frame = std::make_unique<IrFrame>();

  explicit Fixture(double distance_mm) {
    auto model = load_face_model(resolve_facemodel_dir(std::nullopt));
    if (!model) {
      std::cerr << model.error().message << "\n";
      std::exit(1);
    }
    sim = std::make_unique<StructuredLightSimulator>(config, make_dot_pattern(config));
    std::vector<IrFrame> plane(8);
    ProtocolRng calibration(scan_seed(0, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
    for (IrFrame& f : plane) (void)sim->render_plane(config.reference_distance_mm, calibration, f);
    decoder = std::make_unique<SpeckleDecoder>(calibrate_reference(plane, config).value());

    const FaceSynthesizer synth(*model);
    RenderMesh scene = synth.prepare(registration_scan_spec(synth, 4'000'000, 0)).mesh;
    for (Eigen::Vector3f& v : scene.vertices) v.z() += static_cast<float>(distance_mm - 300.0);
    ProtocolRng noise(scan_seed(4'000'000, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
    (void)sim->render(scene, noise, *frame);
  }
};

void BM_DecodeFrame(benchmark::State& state) {
  static Fixture fixture(static_cast<double>(state.range(0)));
  SparseFrame out{};
  for (auto _ : state) {
    if (!fixture.decoder->decode(*fixture.frame, out)) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(out.count);
  }
  state.counters["points"] = out.count;
}
BENCHMARK(BM_DecodeFrame)->Arg(300)->Unit(benchmark::kMicrosecond);

void BM_DetectDots(benchmark::State& state) {
  static Fixture fixture(300.0);
  DotDetector detector(fixture.config);
  std::vector<DetectedDot> dots(16384);
  std::size_t n = 0;
  for (auto _ : state) {
    n = detector.detect(*fixture.frame, dots);
    benchmark::DoNotOptimize(n);
  }
  state.counters["dots"] = static_cast<double>(n);
}
BENCHMARK(BM_DetectDots)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sparseface

BENCHMARK_MAIN();
