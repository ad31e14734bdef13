// PROTOCOLS.md "Unlock": enrol people, then decide accept or reject for
// genuine attempts and for at least a million impostor comparisons, at
// thresholds chosen on validation seeds only.
//
// Every scan goes the product's way: its burst is registered and fused
// (pipeline/burst_registration.h) and recognised (pipeline/face_recognizer.h:
// canonical alignment, depth map, int8 FRNet, constant-time comparison).
// An attempt scores against a person as the best cosine over that person's
// templates (synth/unlock_sets.h: three per person); a burst the
// registration refuses or a cloud that does not fit the canonical face is
// rejected (a false reject for a genuine attempt).
// A comparison is one attempt against one enrolled person.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/result.h"
#include "eval/recognition_metrics.h"
#include "pipeline/nn_inference_network.h"
#include "synth/synthesizer.h"

namespace sparseface::eval {

struct UnlockPopulation {
  std::uint64_t first_enrolled = 0;
  std::uint32_t enrolled = 0;
  std::uint32_t genuine_per_person = 0;  // 0: no genuine attempts (threshold choice needs impostors only)
  std::uint64_t first_impostor = 0;
  std::uint64_t impostor_comparisons = 0;  // at least this many; attempts = ceil(comparisons / enrolled)
};

struct UnlockEvalOptions {
  // Test: enrolled 2,500,000 + i (no recognition set uses them), impostors
  // 3,000,000 on (the protocol's). Validation (thresholds): 150,000 + i and
  // 160,000 on.
  UnlockPopulation test{2'500'000, 200, 20, 3'000'000, 1'000'000};
  UnlockPopulation validation{150'000, 200, 0, 160'000, 1'000'000};
  std::vector<double> fars{1.0 / 50'000.0, 1.0 / 1'000'000.0};
  std::filesystem::path frnet_model;  // empty: <default_frnet_dir()>/frnet.sfnn (the unlock model)
  NetworkPrecision precision = NetworkPrecision::kInt8;
  std::filesystem::path drnet_model;     // empty: default_drnet_model()
  std::filesystem::path canonical_face;  // empty: default_canonical_face()
  // Attempts timed alone on one thread after the rest (burst in, decision out).
  std::uint32_t latency_attempts = 200;
  unsigned threads = 0;
  bool quiet = false;
};

struct UnlockOperatingPoint {
  ThresholdChoice validation;  // the threshold, chosen on validation impostors
  UnlockResult test;           // applied to the test attempts
};

struct UnlockEvalReport {
  std::uint32_t enrolled = 0, templates = 0;
  std::uint64_t genuine_attempts = 0, impostor_attempts = 0;
  std::uint64_t validation_comparisons = 0;
  std::uint64_t refused = 0;             // scans (enrolment or attempt) refused: burst not fused or poor fit
  std::uint32_t enrolment_failures = 0;  // enrolment bursts refused (the person keeps fewer templates)
  std::vector<UnlockOperatingPoint> points;
  std::vector<float> genuine_scores, impostor_scores;  // test, for the plot
  double latency_median_ms = 0, latency_p99_ms = 0;
  std::uint32_t latency_attempts = 0;
  std::uint32_t latency_accepted = 0;  // of those, accepted at the recognizer's default threshold
  double seconds = 0;
};

Result<UnlockEvalReport> evaluate_unlock(const FaceSynthesizer& synth, const UnlockEvalOptions& options);
std::string format_table(const UnlockEvalReport& report);
std::string format_json(const UnlockEvalReport& report);
// unlock_scores.png: the genuine and impostor score distributions with the
// threshold at the strictest FAR.
Status write_unlock_png(const std::filesystem::path& dir, const UnlockEvalReport& report);

}  // namespace sparseface::eval
