// Time to make one dense scan, one sparse frame, one 6-frame sequence and
// one pair of 256 x 256 coordinate maps (PROTOCOLS.md defaults).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>

#include "geometry/coordinate_map.h"
#include "geometry/frame_points.h"
#include "bench/bench_face_model.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

const FaceModel& model() { return bench_face_model(); }

// Identity seeds cycle over validation identities so that no single face is favoured.
std::uint64_t seed(std::int64_t i) { return 100'000 + static_cast<std::uint64_t>(i % 64); }

void BM_BuildFace(benchmark::State& state) {
  const FaceSynthesizer synth(model());
  std::int64_t i = 0;
  for (auto _ : state) {
    PreparedScan scan = synth.prepare(registration_scan_spec(synth, seed(i++)));
    benchmark::DoNotOptimize(scan.mesh.vertices.data());
  }
}
BENCHMARK(BM_BuildFace)->Unit(benchmark::kMillisecond);

void BM_DenseScan(benchmark::State& state) {
  const FaceSynthesizer synth(model());
  const PreparedScan scan = synth.prepare(registration_scan_spec(synth, seed(0)));
  HeadPose pose;
  pose.euler = {20.0, 10.0, 15.0};
  std::size_t points = 0;
  for (auto _ : state) {
    const DenseScan dense = synth.dense_scan(scan, pose);
    points = dense.size();
    benchmark::DoNotOptimize(dense.points.data());
  }
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_DenseScan)->Unit(benchmark::kMillisecond);

void BM_SparseFrame(benchmark::State& state) {
  const FaceSynthesizer synth(model());
  const DenseScan dense = synth.dense_scan(synth.prepare(registration_scan_spec(synth, seed(0))), HeadPose{});
  SparseFrame frame{};
  for (auto _ : state) {
    if (!synth.sparse_frame(dense, seed(0), 0, 0, frame)) state.SkipWithError("sampling failed");
    benchmark::DoNotOptimize(frame.count);
  }
  state.counters["points"] = frame.count;
}
BENCHMARK(BM_SparseFrame)->Unit(benchmark::kMillisecond);

void BM_Sequence6(benchmark::State& state) {
  const FaceSynthesizer synth(model());
  std::int64_t i = 0;
  for (auto _ : state) {
    auto seq = make_protocol_sequence(synth, seed(i++));
    benchmark::DoNotOptimize(seq.ok());
  }
}
BENCHMARK(BM_Sequence6)->Unit(benchmark::kMillisecond);

void BM_RegistrationPair(benchmark::State& state) {
  const FaceSynthesizer synth(model());
  std::int64_t i = 0;
  for (auto _ : state) {
    auto pair = make_registration_pair(synth, RegistrationSet::kStandard, seed(i++));
    benchmark::DoNotOptimize(pair.ok());
  }
}
BENCHMARK(BM_RegistrationPair)->Unit(benchmark::kMillisecond);

// Both coordinate maps of a pair (the DRNet input), buffers reused as a
// pipeline would.
void BM_PairCoordinateMaps256(benchmark::State& state) {
  const FaceSynthesizer synth(model());
  const auto pair = make_registration_pair(synth, RegistrationSet::kStandard, seed(0));
  const auto source = frame_points(pair->source), target = frame_points(pair->target);
  MapGeometry g;
  g.center = pair->centroid.cast<float>();
  CoordinateMap a, b;
  FillScratch scratch;
  for (auto _ : state) {
    make_coordinate_map(source, g, FillOptions{}, a, scratch);
    make_coordinate_map(target, g, FillOptions{}, b, scratch);
    benchmark::DoNotOptimize(a.x.data());
    benchmark::DoNotOptimize(b.x.data());
  }
}
BENCHMARK(BM_PairCoordinateMaps256)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sparseface

BENCHMARK_MAIN();
