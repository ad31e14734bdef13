// Recognition as an unlock attempt runs it (DESIGN.md: the recognition
// stage's share of the unlock budget, one core): a fused burst's canonical
// alignment and depth map, FRNet, and the comparison with the templates;
// then a whole attempt, burst in, decision out. Bursts of validation
// identities; the models are models/frnet/frnet.sfnn and
// models/drnet/drnet.sfnn.
//   taskset -c 0 build/release/bench/recognition_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <vector>

#include "bench/bench_face_model.h"
#include "io/ply.h"
#include "pipeline/burst_registration.h"
#include "pipeline/face_alignment.h"
#include "pipeline/face_recognizer.h"
#include "pipeline/nn_inference_network.h"
#include "synth/unlock_sets.h"

namespace sparseface {
namespace {

const std::filesystem::path kModels = std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models";

const std::vector<SequenceRecord>& bursts() {
  static const std::vector<SequenceRecord> b = [] {
    const FaceSynthesizer synth(bench_face_model());
    std::vector<SequenceRecord> out;
    for (std::uint64_t k = 0; k < 8; ++k)
      out.push_back(make_recognition_sequence(synth, unlock_attempt_entry(100'000 + k, 0)).value());
    return out;
  }();
  return b;
}

BurstRegistration make_burst() {
  return BurstRegistration::create(
             open_inference_network(kModels / "drnet/drnet.sfnn", NetworkPrecision::kInt8).value())
      .value();
}

FaceRecognizer make_recognizer(NetworkPrecision precision) {
  auto face = read_ply_points(kModels / "frnet/canonical_face.ply");
  auto net = open_inference_network(kModels / "frnet/frnet.sfnn", precision);
  if (!face || !net) std::abort();
  return FaceRecognizer::create(std::move(net).value(), *face).value();
}

// Fused clouds of the bursts, made once.
const std::vector<FusedCloud>& clouds() {
  static const std::vector<FusedCloud> c = [] {
    BurstRegistration burst = make_burst();
    std::vector<FusedCloud> out(bursts().size());
    for (std::size_t k = 0; k < out.size(); ++k) {
      if (!burst.run(bursts()[k].frames, out[k])) std::abort();
    }
    return out;
  }();
  return c;
}

// The canonical alignment alone, with arg points for the coarse stage (the
// default, 3000, and fewer); the counters are the largest change of the
// result against the default's over the bursts, at the canonical nose tip.
void BM_Align(benchmark::State& state) {
  auto face = read_ply_points(kModels / "frnet/canonical_face.ply");
  if (!face) std::abort();
  FaceAlignmentOptions options;
  options.coarse_points = static_cast<std::size_t>(state.range(0));
  FaceAligner reference = FaceAligner::create(*face).value();
  FaceAligner aligner = FaceAligner::create(*face, options).value();
  double change_deg = 0, change_mm = 0;
  const Eigen::Vector3d nose(0, 0, 300);
  for (const FusedCloud& c : clouds()) {
    const RigidTransform a = reference.align(c.points).value().to_canonical;
    const RigidTransform b = aligner.align(c.points).value().to_canonical;
    change_deg = std::max(change_deg, angle_between(a.rotation, b.rotation) * 180.0 / std::numbers::pi);
    change_mm = std::max(change_mm, (a.inverse().apply(nose) - b.inverse().apply(nose)).norm());
  }
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(aligner.align(clouds()[k++ % clouds().size()].points));
  state.counters["max_change_deg"] = change_deg;
  state.counters["max_change_mm"] = change_mm;
}
BENCHMARK(BM_Align)->Arg(3000)->Arg(1000)->Arg(600)->Unit(benchmark::kMillisecond);

// Alignment, map and FRNet: arg 0 fp32, 1 int8.
void BM_Embed(benchmark::State& state) {
  FaceRecognizer rec = make_recognizer(state.range(0) ? NetworkPrecision::kInt8 : NetworkPrecision::kFp32);
  Embedding e;
  std::size_t k = 0;
  for (auto _ : state) {
    auto r = rec.embed(clouds()[k++ % clouds().size()].points, e);
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(state.range(0) ? "int8" : "fp32");
}
BENCHMARK(BM_Embed)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The network alone on a prepared map (int8).
void BM_FrnetOnly(benchmark::State& state) {
  FaceRecognizer rec = make_recognizer(NetworkPrecision::kInt8);
  Embedding e;
  if (!rec.embed(clouds()[0].points, e)) std::abort();
  const std::vector<float> map(rec.last_map().begin(), rec.last_map().end());
  for (auto _ : state) benchmark::DoNotOptimize(rec.embed_map(map, e));
}
BENCHMARK(BM_FrnetOnly)->Unit(benchmark::kMillisecond);

// Comparison with N templates (constant time in their values).
void BM_Decide(benchmark::State& state) {
  FaceRecognizer rec = make_recognizer(NetworkPrecision::kInt8);
  std::vector<Embedding> templates(static_cast<std::size_t>(state.range(0)));
  for (std::size_t i = 0; i < templates.size(); ++i) templates[i].values[i % kEmbeddingSize] = 1.0f;
  Embedding probe;
  probe.values[0] = 1.0f;
  for (auto _ : state) benchmark::DoNotOptimize(rec.decide(probe, templates));
}
BENCHMARK(BM_Decide)->Arg(3)->Arg(15)->Unit(benchmark::kMicrosecond);

// A whole attempt: registration and fusion of the burst, recognition, decision.
void BM_UnlockAttempt(benchmark::State& state) {
  BurstRegistration burst = make_burst();
  FaceRecognizer rec = make_recognizer(NetworkPrecision::kInt8);
  FusedCloud cloud;
  Embedding probe;
  const std::vector<Embedding> templates(3);
  std::size_t k = 0;
  for (auto _ : state) {
    auto b = burst.run(bursts()[k++ % bursts().size()].frames, cloud);
    auto r = rec.embed(cloud.points, probe);
    benchmark::DoNotOptimize(b);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(rec.decide(probe, templates));
  }
}
BENCHMARK(BM_UnlockAttempt)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sparseface

BENCHMARK_MAIN();
