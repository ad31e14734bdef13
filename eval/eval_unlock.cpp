#include "eval/eval_unlock.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "eval/eval_recognition.h"
#include "eval/parallel_items.h"
#include "eval/progress.h"
#include "eval/registration_methods.h"
#include "eval/stats.h"
#include "io/ply.h"
#include "pipeline/burst_registration.h"
#include "pipeline/face_recognizer.h"
#include "synth/unlock_sets.h"

namespace sparseface::eval {
namespace {

constexpr float kRefusedScore = -2.0f;  // below every cosine: always rejected

using Clock = std::chrono::steady_clock;

// One thread's product pipeline: burst registration and recognition.
struct Worker {
  std::optional<BurstRegistration> burst;
  std::optional<FaceRecognizer> recognizer;
  FusedCloud cloud;

  // The embedding of a scan's burst, or nothing when the product refuses it.
  // `ms`: the time from the frames in memory to the embedding.
  Result<bool> embed(const std::vector<SparseFrame>& frames, Embedding& out, double* ms = nullptr) {
    const auto t0 = Clock::now();
    auto b = burst->run(frames, cloud);
    if (!b) return b.error();
    bool ok = b->verdict == BurstVerdict::kFused;
    if (ok) {
      auto e = recognizer->embed(cloud.points, out);
      if (!e) return e.error();
      ok = e->verdict == EmbedVerdict::kEmbedded;
    }
    if (ms) *ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return ok;
  }
};

Result<std::vector<Worker>> make_workers(unsigned threads, const UnlockEvalOptions& o) {
  const auto face = read_ply_points(o.canonical_face.empty() ? default_canonical_face() : o.canonical_face);
  if (!face) return Error{face.error().code, "canonical face: " + face.error().message};
  const auto frnet_path = o.frnet_model.empty() ? default_frnet_dir() / "frnet.sfnn" : o.frnet_model;
  const auto drnet_path = o.drnet_model.empty() ? default_drnet_model() : o.drnet_model;
  std::vector<Worker> workers(threads);
  for (Worker& w : workers) {
    auto drnet = open_inference_network(drnet_path, NetworkPrecision::kInt8);
    if (!drnet) return Error{drnet.error().code, drnet_path.string() + ": " + drnet.error().message};
    auto burst = BurstRegistration::create(std::move(drnet).value());
    if (!burst) return burst.error();
    w.burst.emplace(std::move(burst).value());
    auto frnet = open_inference_network(frnet_path, o.precision);
    if (!frnet) return Error{frnet.error().code, frnet_path.string() + ": " + frnet.error().message};
    auto rec = FaceRecognizer::create(std::move(frnet).value(), *face);
    if (!rec) return Error{rec.error().code, frnet_path.string() + ": " + rec.error().message};
    w.recognizer.emplace(std::move(rec).value());
  }
  return workers;
}

// Embeddings of every entry, on all workers; valid[i] = 0 where refused.
Status embed_all(const FaceSynthesizer& synth, std::vector<Worker>& workers,
                 const std::vector<RecognitionEntry>& entries, std::vector<Embedding>& out,
                 std::vector<std::uint8_t>& valid, const std::string& label, bool quiet) {
  const std::size_t n = entries.size();
  out.assign(n, Embedding{});
  valid.assign(n, 0);
  Progress progress(label, n, quiet);
  return for_each_item(n, static_cast<unsigned>(workers.size()), progress, [&](unsigned id, std::size_t i) -> Status {
    auto seq = make_recognition_sequence(synth, entries[i]);
    if (!seq) return seq.error();
    auto ok = workers[id].embed(seq->frames, out[i]);
    if (!ok) return Error{ok.error().code, label + ": " + ok.error().message};
    valid[i] = *ok;
    return ok_status();
  });
}

// Enrolled people's templates: kEnrolmentBursts a person, refused ones invalid.
struct Gallery {
  std::vector<Embedding> templates;
  std::vector<std::uint8_t> valid;
  std::uint32_t people = 0;

  float score(const Embedding& probe, std::uint32_t person) const {
    float best = kRefusedScore;
    for (std::uint32_t k = 0; k < kEnrolmentBursts; ++k) {
      const std::size_t t = person * kEnrolmentBursts + k;
      if (valid[t]) best = std::max(best, FaceRecognizer::similarity(probe, templates[t]));
    }
    return best;
  }
};

std::vector<RecognitionEntry> enrolment_entries(const UnlockPopulation& p) {
  std::vector<RecognitionEntry> out;
  for (std::uint32_t i = 0; i < p.enrolled; ++i) {
    for (const RecognitionEntry& e : unlock_enrolment_entries(p.first_enrolled + i)) out.push_back(e);
  }
  return out;
}

std::vector<RecognitionEntry> impostor_entries(const UnlockPopulation& p) {
  const std::uint64_t attempts = (p.impostor_comparisons + p.enrolled - 1) / std::max<std::uint32_t>(p.enrolled, 1);
  std::vector<RecognitionEntry> out;
  for (std::uint64_t a = 0; a < attempts; ++a) out.push_back(unlock_attempt_entry(p.first_impostor + a, 0));
  return out;
}

struct PopulationScores {
  Gallery gallery;
  std::vector<float> genuine, impostor;
  std::uint64_t impostor_attempts = 0, refused = 0;
  std::uint32_t enrolment_failures = 0;
  std::vector<RecognitionEntry> genuine_entries;
};

Result<PopulationScores> score_population(const FaceSynthesizer& synth, std::vector<Worker>& workers,
                                          const UnlockPopulation& p, const std::string& name, bool quiet) {
  if (p.enrolled == 0) return Error{ErrorCode::kInvalidArgument, name + ": no one enrolled"};
  PopulationScores s;
  s.gallery.people = p.enrolled;
  if (Status st = embed_all(synth, workers, enrolment_entries(p), s.gallery.templates, s.gallery.valid,
                            name + " enrolment", quiet);
      !st)
    return st.error();
  for (std::uint8_t v : s.gallery.valid) s.enrolment_failures += v == 0;
  s.refused += s.enrolment_failures;

  for (std::uint32_t i = 0; i < p.enrolled; ++i) {
    for (std::uint32_t a = 0; a < p.genuine_per_person; ++a) {
      s.genuine_entries.push_back(unlock_attempt_entry(p.first_enrolled + i, a));
    }
  }
  std::vector<Embedding> emb;
  std::vector<std::uint8_t> valid;
  if (!s.genuine_entries.empty()) {
    if (Status st = embed_all(synth, workers, s.genuine_entries, emb, valid, name + " genuine", quiet); !st)
      return st.error();
    for (std::size_t i = 0; i < emb.size(); ++i) {
      const auto person = static_cast<std::uint32_t>(i / p.genuine_per_person);
      s.genuine.push_back(valid[i] ? s.gallery.score(emb[i], person) : kRefusedScore);
      s.refused += valid[i] == 0;
    }
  }
  const std::vector<RecognitionEntry> impostors = impostor_entries(p);
  s.impostor_attempts = impostors.size();
  if (Status st = embed_all(synth, workers, impostors, emb, valid, name + " impostors", quiet); !st) return st.error();
  s.impostor.reserve(impostors.size() * p.enrolled);
  for (std::size_t i = 0; i < emb.size(); ++i) {
    s.refused += valid[i] == 0;
    for (std::uint32_t person = 0; person < p.enrolled; ++person) {
      s.impostor.push_back(valid[i] ? s.gallery.score(emb[i], person) : kRefusedScore);
    }
  }
  return s;
}

}  // namespace

Result<UnlockEvalReport> evaluate_unlock(const FaceSynthesizer& synth, const UnlockEvalOptions& options) {
  const auto start = Clock::now();
  const unsigned threads = std::max(1u, options.threads ? options.threads : std::thread::hardware_concurrency());
  auto workers = make_workers(threads, options);
  if (!workers) return workers.error();

  auto validation = score_population(synth, *workers, options.validation, "validation", options.quiet);
  if (!validation) return validation.error();
  auto test = score_population(synth, *workers, options.test, "test", options.quiet);
  if (!test) return test.error();

  UnlockEvalReport r;
  r.enrolled = options.test.enrolled;
  r.templates = options.test.enrolled * kEnrolmentBursts;
  r.genuine_attempts = test->genuine.size();
  r.impostor_attempts = test->impostor_attempts;
  r.validation_comparisons = validation->impostor.size();
  r.refused = test->refused;
  r.enrolment_failures = test->enrolment_failures;
  for (double far : options.fars) {
    auto choice = choose_threshold(validation->impostor, far);
    if (!choice) return choice.error();
    auto applied = apply_threshold(test->genuine, test->impostor, choice->threshold);
    if (!applied) return applied.error();
    r.points.push_back({*choice, *applied});
  }

  // Latency: attempts one after another on one thread, nothing else running.
  Worker& w = (*workers)[0];
  std::vector<double> ms;
  const std::size_t attempts = std::min<std::size_t>(options.latency_attempts, test->genuine_entries.size());
  for (std::size_t i = 0; i < attempts; ++i) {
    const RecognitionEntry& e = test->genuine_entries[i];
    auto seq = make_recognition_sequence(synth, e);
    if (!seq) return seq.error();
    Embedding probe;
    const auto t0 = Clock::now();
    auto ok = w.embed(seq->frames, probe);
    if (!ok) return ok.error();
    const std::uint32_t person = static_cast<std::uint32_t>(i / options.test.genuine_per_person);
    const Decision d = w.recognizer->decide(
        probe, std::span(test->gallery.templates).subspan(person * kEnrolmentBursts, kEnrolmentBursts));
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    r.latency_accepted += *ok && d.accept;
  }
  r.latency_attempts = static_cast<std::uint32_t>(ms.size());
  if (!ms.empty()) {
    r.latency_median_ms = median(ms);
    r.latency_p99_ms = quantile(ms, 0.99);
  }
  r.genuine_scores = std::move(test->genuine);
  r.impostor_scores = std::move(test->impostor);
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

std::string format_table(const UnlockEvalReport& r) {
  std::ostringstream o;
  o << "unlock: " << r.enrolled << " people enrolled (" << r.templates << " templates, " << r.enrolment_failures
    << " enrolment bursts refused), " << r.genuine_attempts << " genuine attempts, " << r.impostor_attempts
    << " impostor attempts = " << r.impostor_scores.size() << " comparisons; thresholds from "
    << r.validation_comparisons << " validation comparisons; scans refused " << r.refused << "\n";
  char line[320];
  std::snprintf(line, sizeof line, "%-12s %10s %8s %8s %12s %14s %12s %10s\n", "target FAR", "threshold", "FRR%",
                "FRR%ub95", "false acc.", "comparisons", "FAR", "FAR ub95");
  o << line;
  for (const UnlockOperatingPoint& p : r.points) {
    const UnlockResult& t = p.test;
    std::snprintf(line, sizeof line, "1/%-10.0f %10.5f %8.2f %8.2f %12llu %14llu %12.3g %10.3g\n",
                  1.0 / p.validation.target_far, static_cast<double>(t.threshold), 100.0 * t.frr, 100.0 * t.frr_upper95,
                  static_cast<unsigned long long>(t.false_accepts),
                  static_cast<unsigned long long>(t.impostor_comparisons), t.far, t.far_upper95);
    o << line;
  }
  std::snprintf(line, sizeof line,
                "latency of one attempt (burst in, decision out, one thread): median %.2f ms, p99 %.2f ms over %u\n",
                r.latency_median_ms, r.latency_p99_ms, r.latency_attempts);
  o << line;
  return o.str();
}

std::string format_json(const UnlockEvalReport& r) {
  nlohmann::json j;
  j["enrolled"] = r.enrolled;
  j["templates"] = r.templates;
  j["enrolment_failures"] = r.enrolment_failures;
  j["genuine_attempts"] = r.genuine_attempts;
  j["impostor_attempts"] = r.impostor_attempts;
  j["impostor_comparisons"] = r.impostor_scores.size();
  j["validation_comparisons"] = r.validation_comparisons;
  j["refused"] = r.refused;
  for (const UnlockOperatingPoint& p : r.points) {
    const UnlockResult& t = p.test;
    j["points"].push_back({{"target_far", p.validation.target_far},
                           {"threshold", t.threshold},
                           {"validation_far", p.validation.far()},
                           {"frr", t.frr},
                           {"frr_upper95", t.frr_upper95},
                           {"false_rejects", t.false_rejects},
                           {"false_accepts", t.false_accepts},
                           {"far", t.far},
                           {"far_upper95", t.far_upper95}});
  }
  j["latency_ms"] = {{"median", r.latency_median_ms}, {"p99", r.latency_p99_ms}, {"attempts", r.latency_attempts}};
  j["seconds"] = r.seconds;
  return j.dump(2);
}

Status write_unlock_png(const std::filesystem::path& dir, const UnlockEvalReport& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const float threshold = r.points.empty() ? 0.0f : r.points.back().test.threshold;
  // Refused scans have no score to show.
  std::vector<float> genuine, impostor;
  for (float v : r.genuine_scores)
    if (v > kRefusedScore) genuine.push_back(v);
  for (float v : r.impostor_scores)
    if (v > kRefusedScore) impostor.push_back(v);
  return write_png(dir / "unlock_scores.png", score_histogram_figure("Unlock: test scores (attempt vs enrolled person)",
                                                                     genuine, impostor, threshold));
}

}  // namespace sparseface::eval
