// Registration as the pipeline runs it (DESIGN.md budget: 1.5 ms per frame,
// both passes, one core): the reference prepared once per burst, then each
// frame registered. Pairs of validation identities; the model is
// models/drnet/drnet.sfnn unless SPARSEFACE_DRNET_MODEL says otherwise.
//   taskset -c 0 build/release/bench/registration_bench
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "bench/bench_face_model.h"
#include "pipeline/burst_registration.h"
#include "pipeline/frame_registration.h"
#include "pipeline/nn_inference_network.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

std::filesystem::path model_path() {
  if (const char* env = std::getenv("SPARSEFACE_DRNET_MODEL"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models/drnet/drnet.sfnn";
}

const FaceModel& face_model() { return bench_face_model(); }

const std::vector<PairRecord>& pairs() {
  static const std::vector<PairRecord> p = [] {
    const FaceSynthesizer synth(face_model());
    std::vector<PairRecord> out;
    for (std::uint64_t k = 0; k < 16; ++k)
      out.push_back(
          make_registration_pair(synth, k % 2 ? RegistrationSet::kDifficult : RegistrationSet::kStandard, 100000 + k)
              .value());
    return out;
  }();
  return p;
}

FrameRegistration make(NetworkPrecision precision, int passes, bool refine) {
  auto net = open_inference_network(model_path(), precision);
  if (!net) std::abort();
  FrameRegistrationOptions o;
  o.drnet.passes = passes;
  o.refine.enabled = refine;
  return FrameRegistration::create(std::move(net).value(), o).value();
}

// One frame against a prepared reference: args precision (0 fp32, 1 int8,
// 2 int8 with 7-bit weights, 3 with 7-bit weights and activations), passes,
// refine.
void BM_RegisterFrame(benchmark::State& state) {
  constexpr NetworkPrecision kPrecisions[] = {NetworkPrecision::kFp32, NetworkPrecision::kInt8,
                                              NetworkPrecision::kInt8SevenBit,
                                              NetworkPrecision::kInt8SevenBitActivations};
  constexpr const char* kNames[] = {"fp32", "int8", "int8 7-bit weights", "int8 7-bit weights and activations"};
  FrameRegistration reg = make(kPrecisions[state.range(0)], static_cast<int>(state.range(1)), state.range(2) != 0);
  const auto& p = pairs();
  std::size_t k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const PairRecord& pair = p[k++ % p.size()];
    if (!reg.set_reference(pair.target).ok()) std::abort();
    state.ResumeTiming();
    auto r = reg.register_frame(pair.source);
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(std::string(kNames[state.range(0)]) + (state.range(1) == 2 ? ", 2 passes" : ", 1 pass") +
                 (state.range(2) ? " + ICP + quality" : " + quality"));
}
BENCHMARK(BM_RegisterFrame)
    ->Args({1, 2, 1})
    ->Args({2, 2, 1})
    ->Args({3, 2, 1})
    ->Args({1, 2, 0})
    ->Args({1, 1, 0})
    ->Args({0, 2, 1})
    ->Args({0, 1, 0})
    ->Unit(benchmark::kMicrosecond);

// Once per burst: the reference's map, KD-tree, cell grid and normals.
void BM_SetReference(benchmark::State& state) {
  FrameRegistration reg = make(NetworkPrecision::kInt8, 2, true);
  const auto& p = pairs();
  std::size_t k = 0;
  for (auto _ : state) {
    auto s = reg.set_reference(p[k++ % p.size()].target);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SetReference)->Unit(benchmark::kMicrosecond);

// A whole burst of 6 (reference preparation, 5 registrations, fusion and
// denoising), int8, as the pipeline runs it.
void BM_Burst(benchmark::State& state) {
  auto net = open_inference_network(model_path(), NetworkPrecision::kInt8);
  if (!net) std::abort();
  auto burst = BurstRegistration::create(std::move(net).value()).value();
  const FaceSynthesizer synth(face_model());
  std::vector<SequenceRecord> seqs;
  for (std::uint64_t k = 0; k < 4; ++k) seqs.push_back(make_protocol_sequence(synth, 100100 + k).value());
  FusedCloud cloud;
  std::size_t k = 0;
  for (auto _ : state) {
    auto r = burst.run(seqs[k++ % seqs.size()].frames, cloud);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Burst)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sparseface

BENCHMARK_MAIN();
