// ICP costs on protocol frames (~1,000 points): target preparation (KD-tree,
// normals), one iteration (correspondences + estimate), a few iterations from
// a close start (the refinement after DRNet), and the full protocol baseline
// from the centroid guess. Run with taskset -c 1; shared VMs drift (bench/README.md).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>
#include <vector>

#include "geometry/frame_points.h"
#include "geometry/icp.h"
#include "bench/bench_face_model.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

const FaceModel& model() { return bench_face_model(); }

// 16 validation pairs (standard construction), made once; benchmarks cycle through them.
const std::vector<PairRecord>& pairs() {
  static const std::vector<PairRecord> p = [] {
    const FaceSynthesizer synth(model());
    std::vector<PairRecord> out;
    for (std::uint64_t s = 0; s < 16; ++s) {
      auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kValidationFirstIdentity + s);
      if (!pair) std::exit(1);
      out.push_back(std::move(pair).value());
    }
    return out;
  }();
  return p;
}

// The truth in camera coordinates, moved by about 1 degree and 1 mm: the
// start a network's estimate gives the refinement.
RigidTransform near_truth(const PairRecord& pair) {
  const RigidTransform truth = RigidTransform::about_pivot(pair.truth.rotation, pair.centroid, pair.truth.translation);
  RigidTransform nudge =
      RigidTransform::about_pivot(Quaternion::from_euler({0.6, -0.5, 0.6}), pair.centroid, {0.6, -0.5, 0.6});
  return nudge * truth;
}

void BM_PrepareTarget(benchmark::State& state) {
  const bool normals = state.range(0) != 0;
  IcpTarget target;
  std::size_t i = 0;
  for (auto _ : state) {
    const Status s = target.prepare(pairs()[i++ % pairs().size()].target, normals);
    benchmark::DoNotOptimize(s.ok());
  }
  state.SetLabel(normals ? "kd-tree + normals" : "kd-tree only");
}
BENCHMARK(BM_PrepareTarget)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Exactly `iterations` point-to-plane iterations from near the truth (the
// relative criteria switched off), target prepared outside the loop;
// correspondences from the KD-tree (range(1) = 0) or the cell grid (1).
void BM_IcpPlaneIterations(benchmark::State& state) {
  const auto iterations = static_cast<std::uint32_t>(state.range(0));
  const bool grid = state.range(1) != 0;
  std::vector<IcpTarget> targets(pairs().size());
  for (std::size_t k = 0; k < pairs().size(); ++k) {
    if (!targets[k].prepare(pairs()[k].target)) std::exit(1);
  }
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  IcpOptions o;
  o.criteria.max_iterations = iterations;
  o.criteria.relative_fitness = o.criteria.relative_rmse = 0.0;
  o.search = grid ? CorrespondenceSearch::kProjectiveGrid : CorrespondenceSearch::kKdTree;
  std::size_t i = 0, points = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % pairs().size();
    auto r = aligner.align(pairs()[k].source, targets[k], plane, o, near_truth(pairs()[k]));
    benchmark::DoNotOptimize(r.ok());
    points += pairs()[k].source.count;
  }
  state.counters["source_points"] = static_cast<double>(points) / static_cast<double>(i);
  state.SetLabel(grid ? "cell grid" : "kd-tree");
}
BENCHMARK(BM_IcpPlaneIterations)->ArgsProduct({{0, 1, 3, 10}, {0, 1}})->Unit(benchmark::kMicrosecond);

// The protocol's baseline from the centroid guess, target preparation included
// (what `eval registration` times as icp-plane / icp-point).
void BM_IcpProtocolBaseline(benchmark::State& state) {
  const bool plane_metric = state.range(0) != 0;
  IcpTarget target;
  IcpAligner aligner;
  const PointToPlaneEstimator plane;
  const PointToPointEstimator point;
  std::size_t i = 0;
  double iterations = 0;
  for (auto _ : state) {
    const PairRecord& pair = pairs()[i++ % pairs().size()];
    if (!target.prepare(pair.target, plane_metric)) std::exit(1);
    auto r =
        aligner.align(pair.source, target, plane_metric ? static_cast<const TransformationEstimator&>(plane) : point);
    iterations += r.ok() ? r->iterations : 0;
  }
  state.counters["iterations"] = iterations / static_cast<double>(i);
  state.SetLabel(plane_metric ? "point-to-plane" : "point-to-point");
}
BENCHMARK(BM_IcpProtocolBaseline)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sparseface

BENCHMARK_MAIN();
