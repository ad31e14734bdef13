#include "eval/eval_recognition.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "eval/parallel_items.h"
#include "eval/progress.h"
#include "pipeline/face_recognizer.h"

namespace sparseface::eval {

const char* to_string(RecognitionSetting setting) {
  switch (setting) {
    case RecognitionSetting::kF: return "F";
    case RecognitionSetting::kH: return "H";
    case RecognitionSetting::kHf: return "Hf";
    case RecognitionSetting::kL: return "L";
    case RecognitionSetting::kS: return "S";
  }
  return "?";
}

std::optional<RecognitionSetting> parse_recognition_setting(std::string_view name) {
  for (RecognitionSetting s : kAllRecognitionSettings) {
    if (name == to_string(s)) return s;
  }
  return std::nullopt;
}

std::filesystem::path default_frnet_dir() {
  if (const char* env = std::getenv("SPARSEFACE_FRNET_DIR"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models" / "frnet";
}

namespace {

// Which network a setting runs and which of a scan's inputs it reads.
RecognitionSetting network_of(RecognitionSetting s) {
  return s == RecognitionSetting::kHf ? RecognitionSetting::kH : s;
}

std::span<const float> input_of(RecognitionSetting s, const RecognitionInputs& in) {
  switch (s) {
    case RecognitionSetting::kF:
    case RecognitionSetting::kHf: return in.fused;
    case RecognitionSetting::kH: return in.dense;
    case RecognitionSetting::kL: return in.single;
    case RecognitionSetting::kS: return in.stacked;
  }
  return {};
}

struct Method {
  std::string name;
  RecognitionSetting setting;
  std::filesystem::path model;
  NetworkPrecision precision;
};

// One worker's own copies: the input builder and every network.
struct Worker {
  std::optional<RecognitionInputBuilder> builder;
  std::vector<std::unique_ptr<InferenceNetwork>> networks;
  RecognitionInputs inputs;
};

// Scans of the set in one list: the gallery first, then the probes.
struct Scans {
  std::vector<RecognitionEntry> entries;
  std::size_t gallery = 0;
};

constexpr float kBaselineMinOverlap = 0.2f;  // of the map's pixels
constexpr float kBaselineNoOverlapScore = -1000.0f;

float depth_rms_score(std::span<const float> a, std::span<const float> b, float depth_range_mm) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] <= 0.0f || b[i] <= 0.0f) continue;
    const double d = double(a[i] - b[i]) * double(depth_range_mm);
    sum += d * d;
    ++n;
  }
  if (static_cast<float>(n) < kBaselineMinOverlap * static_cast<float>(a.size())) return kBaselineNoOverlapScore;
  return -static_cast<float>(std::sqrt(sum / n));
}

}  // namespace

Result<RecognitionEvalReport> evaluate_recognition(const FaceSynthesizer& synth,
                                                   const RecognitionEvalOptions& options) {
  auto set = make_recognition_set(options.set);
  if (!set) return Error{ErrorCode::kInvalidArgument, "recognition set must be B, C or U, not '" + options.set + "'"};
  const std::filesystem::path dir = options.model_dir.empty() ? default_frnet_dir() : options.model_dir;
  const std::vector<RecognitionSetting> settings =
      options.settings.empty()
          ? std::vector<RecognitionSetting>(std::begin(kAllRecognitionSettings), std::end(kAllRecognitionSettings))
          : options.settings;
  std::vector<Method> methods;
  for (RecognitionSetting s : settings) {
    const auto model = dir / (std::string("frnet_") + to_string(network_of(s)) + ".sfnn");
    if (!std::filesystem::exists(model)) {
      return Error{ErrorCode::kIo, model.string() + ": no such model (models/frnet/README.md says how to train it)"};
    }
    if (options.int8) methods.push_back({std::string(to_string(s)) + " int8", s, model, NetworkPrecision::kInt8});
    if (options.fp32) methods.push_back({std::string(to_string(s)) + " fp32", s, model, NetworkPrecision::kFp32});
  }
  if (methods.empty() && !options.baseline) return Error{ErrorCode::kInvalidArgument, "nothing to evaluate"};

  Scans scans;
  scans.entries = set->gallery;
  scans.gallery = set->gallery.size();
  const std::size_t probes = options.max_probes ? std::min(options.max_probes, set->probes.size()) : set->probes.size();
  scans.entries.insert(scans.entries.end(), set->probes.begin(), set->probes.begin() + probes);

  RecognitionInputOptions input_options = options.inputs;
  bool need_dense = false;
  for (const Method& m : methods) need_dense |= m.setting == RecognitionSetting::kH;
  input_options.dense = need_dense;
  input_options.sequence = true;

  const unsigned threads = std::max(1u, options.threads ? options.threads : std::thread::hardware_concurrency());
  std::vector<Worker> workers(threads);
  for (Worker& w : workers) {
    auto b = RecognitionInputBuilder::create(synth, input_options);
    if (!b) return b.error();
    w.builder.emplace(std::move(b).value());
    for (const Method& m : methods) {
      auto net = open_inference_network(m.model, m.precision);
      if (!net) return Error{net.error().code, m.model.string() + ": " + net.error().message};
      const std::size_t channels = m.setting == RecognitionSetting::kS ? RegistrationProtocol{}.frames : 1;
      if ((*net)->input_size() != channels * w.builder->plane_size() || (*net)->output_size() != kEmbeddingSize) {
        return Error{ErrorCode::kInvalidArgument,
                     m.model.string() + ": expects " + std::to_string((*net)->input_size()) + " inputs and " +
                         std::to_string((*net)->output_size()) + " outputs, not this map size and a 512-d embedding"};
      }
      w.networks.push_back(std::move(net).value());
    }
  }

  const std::size_t n = scans.entries.size(), plane = workers[0].builder->plane_size();
  std::vector<std::vector<Embedding>> embeddings(methods.size(), std::vector<Embedding>(n));
  std::vector<float> baseline_maps(options.baseline ? n * plane : 0);
  std::vector<std::uint8_t> rejected(n, 0), poor(n, 0);
  Progress progress("recognition " + options.set, n, options.quiet);
  const auto start = std::chrono::steady_clock::now();
  const Status status = for_each_item(n, threads, progress, [&](unsigned id, std::size_t i) -> Status {
    Worker& w = workers[id];
    if (Status s = w.builder->build(scans.entries[i], w.inputs); !s) return s;
    for (std::size_t k = 0; k < methods.size(); ++k) {
      auto y = w.networks[k]->run(input_of(methods[k].setting, w.inputs));
      if (!y) return Error{y.error().code, methods[k].name + ": " + y.error().message};
      FaceRecognizer::to_unit(*y, embeddings[k][i]);
    }
    rejected[i] = w.inputs.burst.verdict != BurstVerdict::kFused;
    poor[i] = !w.inputs.fused_map.alignment.accepted;
    if (options.baseline) std::copy(w.inputs.fused.begin(), w.inputs.fused.end(), baseline_maps.begin() + i * plane);
    return ok_status();
  });
  if (!status) return status.error();

  RecognitionEvalReport report;
  report.set = options.set;
  report.identities = set->identities;
  report.gallery = scans.gallery;
  report.probes = probes;
  for (std::size_t i = 0; i < n; ++i) {
    report.rejected_bursts += rejected[i];
    report.poor_fits += poor[i];
  }
  std::vector<SubjectId> gallery_subject(scans.gallery), probe_subject(probes);
  for (std::size_t g = 0; g < scans.gallery; ++g) gallery_subject[g] = scans.entries[g].subject;
  for (std::size_t p = 0; p < probes; ++p) probe_subject[p] = scans.entries[scans.gallery + p].subject;

  const auto score = [&](const std::string& name, auto&& similarity) -> Status {
    ScoreMatrix m;
    m.probes = probes;
    m.gallery = scans.gallery;
    m.values.resize(probes * scans.gallery);
    for (std::size_t p = 0; p < probes; ++p) {
      for (std::size_t g = 0; g < scans.gallery; ++g)
        m.values[p * scans.gallery + g] = similarity(scans.gallery + p, g);
    }
    auto r = recognition_metrics(m, probe_subject, gallery_subject, options.metrics);
    if (!r) return Error{r.error().code, name + ": " + r.error().message};
    report.methods.push_back({name, std::move(r).value()});
    return ok_status();
  };
  for (std::size_t k = 0; k < methods.size(); ++k) {
    const auto& e = embeddings[k];
    if (Status s = score(methods[k].name,
                         [&](std::size_t p, std::size_t g) { return FaceRecognizer::similarity(e[p], e[g]); });
        !s)
      return s.error();
  }
  if (options.baseline) {
    const float range = input_options.map.depth_range_mm;
    if (Status s = score("depth-rms",
                         [&](std::size_t p, std::size_t g) {
                           return depth_rms_score(std::span(baseline_maps).subspan(p * plane, plane),
                                                  std::span(baseline_maps).subspan(g * plane, plane), range);
                         });
        !s)
      return s.error();
  }
  for (std::size_t a = 0; a < methods.size(); ++a) {
    for (std::size_t b = 0; b < methods.size(); ++b) {
      if (methods[a].setting != methods[b].setting || methods[a].precision != NetworkPrecision::kInt8 ||
          methods[b].precision != NetworkPrecision::kFp32)
        continue;
      PrecisionAgreement agreement{to_string(methods[a].setting), 0.0, 1.0, n};
      for (std::size_t i = 0; i < n; ++i) {
        const double c = FaceRecognizer::similarity(embeddings[a][i], embeddings[b][i]);
        agreement.mean_cosine += c / static_cast<double>(n);
        agreement.min_cosine = std::min(agreement.min_cosine, c);
      }
      report.int8_vs_fp32.push_back(agreement);
    }
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

std::string format_table(const RecognitionEvalReport& r) {
  std::ostringstream o;
  o << "recognition set " << r.set << ": " << r.identities << " identities, " << r.gallery << " gallery scans, "
    << r.probes << " probes; bursts refused " << r.rejected_bursts << ", poor fits " << r.poor_fits << "; "
    << static_cast<int>(r.seconds) << " s\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %8s %8s %8s %14s %8s\n", "method", "rank-1%", "rank-5%", "rank-10%",
                "TAR%@FAR1e-3", "EER%");
  o << line;
  for (const MethodRecognition& m : r.methods) {
    const auto& x = m.result;
    const auto rank = [&](std::size_t k) { return x.cmc.size() >= k ? 100.0 * x.cmc[k - 1] : 0.0; };
    std::snprintf(line, sizeof line, "%-12s %8.2f %8.2f %8.2f %14.2f %8.2f\n", m.name.c_str(), 100.0 * x.rank1, rank(5),
                  rank(10), 100.0 * x.at_far.tar, 100.0 * x.eer.rate);
    o << line;
  }
  for (const PrecisionAgreement& a : r.int8_vs_fp32) {
    std::snprintf(line, sizeof line, "%s int8 vs fp32 embeddings: cosine mean %.5f, worst %.5f over %zu scans\n",
                  a.setting.c_str(), a.mean_cosine, a.min_cosine, a.scans);
    o << line;
  }
  return o.str();
}

std::string format_json(const RecognitionEvalReport& r) {
  nlohmann::json j;
  j["set"] = r.set;
  j["identities"] = r.identities;
  j["gallery"] = r.gallery;
  j["probes"] = r.probes;
  j["rejected_bursts"] = r.rejected_bursts;
  j["poor_fits"] = r.poor_fits;
  j["seconds"] = r.seconds;
  for (const MethodRecognition& m : r.methods) {
    const auto& x = m.result;
    nlohmann::json roc = nlohmann::json::array();
    for (const OperatingPoint& p : x.roc) roc.push_back({{"far", p.far()}, {"tar", p.tar}, {"threshold", p.threshold}});
    j["methods"].push_back({{"name", m.name},
                            {"rank1", x.rank1},
                            {"cmc", x.cmc},
                            {"far", x.at_far.target_far},
                            {"tar_at_far", x.at_far.tar},
                            {"threshold_at_far", x.at_far.threshold},
                            {"impostors_accepted_at_far", x.at_far.impostors_accepted},
                            {"eer", x.eer.rate},
                            {"genuine_pairs", x.genuine_pairs},
                            {"impostor_pairs", x.impostor_pairs},
                            {"closed_set_probes", x.closed_set_probes},
                            {"roc", roc}});
  }
  for (const PrecisionAgreement& a : r.int8_vs_fp32) {
    j["int8_vs_fp32"].push_back(
        {{"setting", a.setting}, {"mean_cosine", a.mean_cosine}, {"min_cosine", a.min_cosine}, {"scans", a.scans}});
  }
  return j.dump(2);
}

Status write_recognition_pngs(const std::filesystem::path& dir, const RecognitionEvalReport& r) {
  std::vector<NamedRecognition> named;
  for (const MethodRecognition& m : r.methods) named.push_back({m.name, &m.result});
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (Status s = write_png(dir / ("recognition_" + r.set + "_cmc.png"), cmc_figure("CMC, set " + r.set, named)); !s)
    return s;
  return write_png(dir / ("recognition_" + r.set + "_roc.png"), roc_figure("ROC, set " + r.set, named));
}

}  // namespace sparseface::eval
