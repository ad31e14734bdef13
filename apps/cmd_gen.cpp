#include "apps/cmd_gen.h"

#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "apps/options.h"
#include "eval/progress.h"
#include "eval/ordered_parallel.h"
#include "eval/previews.h"
#include "io/dataset_file.h"
#include "synth/recognition_sets.h"
#include "synth/registration_sets.h"

namespace sparseface::apps {
namespace {

struct GenCommon {
  ModelOption model;
  ProtocolOptions protocol;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  bool quiet = false;
  void add(CLI::App& app) {
    model.add(app);
    protocol.add(app);
    app.add_option("--threads", threads, "Worker threads (output is identical for any count)")
        ->capture_default_str()
        ->check(CLI::Range(1u, 256u));
    app.add_flag("-q,--quiet", quiet, "No progress on stderr");
  }
};

std::uint64_t split_first_identity(const std::string& split, RegistrationSet set) {
  if (split == "train") return kTrainingFirstIdentity;
  if (split == "validation") return kValidationFirstIdentity;
  return set == RegistrationSet::kStandard ? kStandardSetFirstIdentity : kDifficultSetFirstIdentity;
}

int report(const Status& status, const std::string& what) {
  if (!status) {
    std::cerr << "\nsparseface gen: " << what << ": " << status.error().message << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

// --- gen registration -------------------------------------------------------

struct RegistrationArgs {
  GenCommon common;
  MapOptions maps;
  std::string set = "standard";
  std::string split = "test";
  std::optional<std::uint64_t> first_identity;
  std::uint64_t count = kRegistrationSetPairs;
  std::string out;
  std::string previews;
  std::uint32_t preview_count = 4;
};

int run_registration(const RegistrationArgs& a) {
  const RegistrationSet set = *parse_registration_set(a.set);
  auto model = a.common.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model, a.common.protocol.synth);
  const std::uint64_t first = a.first_identity.value_or(split_first_identity(a.split, set));

  auto writer = DatasetWriter::create(a.out, DatasetKind::kPairs);
  if (!writer) return report(writer.error(), a.out);
  eval::Progress progress("gen registration " + a.set, a.count, a.common.quiet);
  std::uint64_t previews_left = a.previews.empty() ? 0 : a.preview_count;
  const Status status = eval::generate_ordered<PairRecord>(
      a.count, a.common.threads,
      [&](std::uint64_t i) { return make_registration_pair(synth, set, first + i, a.common.protocol.registration); },
      [&](const PairRecord& pair) -> Status {
        if (previews_left > 0) {
          --previews_left;
          if (Status s = eval::write_pair_previews(a.previews, pair, a.maps.geometry(Eigen::Vector3f::Zero())); !s)
            return s;
        }
        return writer->append(pair);
      },
      [&](std::uint64_t done) { progress.update(done); });
  if (!status) return report(status, a.out);
  if (Status s = writer->close(); !s) return report(s, a.out);
  progress.finish();
  std::cout << "wrote " << a.count << " " << a.set << " pairs (identities " << first << " to " << first + a.count - 1
            << ") to " << a.out << "\n";
  return kExitOk;
}

// --- gen sequences ----------------------------------------------------------

struct SequenceArgs {
  GenCommon common;
  std::uint64_t first_identity = kTrainingFirstIdentity;
  std::uint64_t count = 1000;
  std::uint32_t scan = 0;
  std::string out;
};

int run_sequences(const SequenceArgs& a) {
  auto model = a.common.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model, a.common.protocol.synth);
  auto writer = DatasetWriter::create(a.out, DatasetKind::kSequences);
  if (!writer) return report(writer.error(), a.out);
  eval::Progress progress("gen sequences", a.count, a.common.quiet);
  const Status status = eval::generate_ordered<SequenceRecord>(
      a.count, a.common.threads,
      [&](std::uint64_t i) {
        return make_protocol_sequence(synth, a.first_identity + i, a.scan, a.common.protocol.registration);
      },
      [&](const SequenceRecord& r) { return writer->append(r); }, [&](std::uint64_t done) { progress.update(done); });
  if (!status) return report(status, a.out);
  if (Status s = writer->close(); !s) return report(s, a.out);
  progress.finish();
  std::cout << "wrote " << a.count << " sequences of " << a.common.protocol.registration.frames << " frames to "
            << a.out << "\n";
  return kExitOk;
}

// --- gen recognition --------------------------------------------------------

struct RecognitionArgs {
  GenCommon common;
  std::string set = "B";
  std::string out = "data";
  bool sequences = false;
  std::optional<std::uint64_t> first_identity;
  std::uint32_t identities = 888;
  std::uint32_t scans = 15;
};

nlohmann::json entry_json(const RecognitionEntry& e) {
  return {{"subject", e.subject},
          {"identity_seed", e.identity_seed},
          {"scan", e.scan},
          {"expression", std::string(to_string(e.expression))},
          {"intensity", e.intensity},
          {"roll", e.base_pose.roll},
          {"pitch", e.base_pose.pitch},
          {"yaw", e.base_pose.yaw},
          {"occluder", std::string(to_string(e.occluder))}};
}

Status write_entries(const FaceSynthesizer& synth, const RegistrationProtocol& protocol,
                     const std::vector<RecognitionEntry>& entries, const std::filesystem::path& path,
                     const GenCommon& common, const std::string& label) {
  auto writer = DatasetWriter::create(path, DatasetKind::kSequences);
  if (!writer) return writer.error();
  eval::Progress progress(label, entries.size(), common.quiet);
  Status status = eval::generate_ordered<SequenceRecord>(
      entries.size(), common.threads,
      [&](std::uint64_t i) { return make_recognition_sequence(synth, entries[i], protocol); },
      [&](const SequenceRecord& r) { return writer->append(r); }, [&](std::uint64_t done) { progress.update(done); });
  if (!status) return status;
  progress.finish();
  return writer->close();
}

int run_recognition(const RecognitionArgs& a) {
  std::optional<RecognitionSet> set;
  if (a.set == "train" || a.set == "validation") {
    const std::uint64_t first =
        a.first_identity.value_or(a.set == "validation" ? kValidationFirstIdentity : kTrainingFirstIdentity);
    set = make_recognition_training_set(first, a.identities, a.scans, a.set);
  } else {
    set = make_recognition_set(a.set);
  }
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return report(Error{ErrorCode::kIo, ec.message()}, a.out);

  nlohmann::json manifest;
  manifest["format"] = "sparseface-recognition-set-v1";
  manifest["set"] = set->name;
  manifest["identities"] = set->identities;
  manifest["frames"] = a.common.protocol.registration.frames;
  manifest["gallery"] = nlohmann::json::array();
  manifest["probes"] = nlohmann::json::array();
  for (const auto& e : set->gallery) manifest["gallery"].push_back(entry_json(e));
  for (const auto& e : set->probes) manifest["probes"].push_back(entry_json(e));
  const std::filesystem::path manifest_path = std::filesystem::path(a.out) / (set->name + ".json");
  {
    std::ofstream f(manifest_path);
    f << manifest.dump(1) << "\n";
    if (!f) return report(Error{ErrorCode::kIo, "write failed"}, manifest_path.string());
  }
  std::cout << "wrote " << manifest_path.string() << ": " << set->gallery.size() << " gallery, " << set->probes.size()
            << " probes, " << set->identities << " identities\n";
  if (!a.sequences) return kExitOk;

  auto model = a.common.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model, a.common.protocol.synth);
  for (const auto& [entries, role] : {std::pair{&set->gallery, "gallery"}, std::pair{&set->probes, "probes"}}) {
    const std::filesystem::path path = std::filesystem::path(a.out) / (set->name + "." + role + ".sfd");
    const Status s =
        write_entries(synth, a.common.protocol.registration, *entries, path, a.common, "gen " + set->name + " " + role);
    if (!s) return report(s, path.string());
    std::cout << "wrote " << path.string() << ": " << entries->size() << " sequences\n";
  }
  return kExitOk;
}

void list_expressions() {
  for (std::size_t e = 0; e < static_cast<std::size_t>(NamedExpression::kCount); ++e) {
    const auto named = static_cast<NamedExpression>(e);
    std::cout << to_string(named) << ":";
    for (const ShapeWeight& w : named_expression_recipe(named)) std::cout << " " << w.shape << "=" << w.weight;
    std::cout << "\n";
  }
  std::cout << "(\"_*\" = both the _L and the _R shape; weights scale with the intensity)\n";
}

}  // namespace

void add_gen_command(CLI::App& app, int& exit_code) {
  CLI::App* gen = app.add_subcommand("gen", "Write the protocol's datasets (deterministic from seeds)");
  gen->require_subcommand(0, 1);
  auto list = std::make_shared<bool>(false);
  gen->add_flag("--list-expressions", *list, "Print the named expressions' blend-shape recipes");
  gen->callback([gen, list, &exit_code] {
    if (*list) {
      list_expressions();
      exit_code = kExitOk;
    } else if (gen->get_subcommands().empty()) {
      std::cout << gen->help();
      exit_code = kExitUsage;
    }
  });

  auto reg = std::make_shared<RegistrationArgs>();
  CLI::App* r = gen->add_subcommand("registration", "Registration pairs (Tables 2 and 3): standard or difficult");
  reg->common.add(*r);
  reg->maps.add(*r);
  r->add_option("--set", reg->set, "standard | difficult")
      ->capture_default_str()
      ->check(CLI::IsMember({"standard", "difficult"}));
  r->add_option("--split", reg->split, "test (the protocol's set) | train | validation: picks the identity seeds")
      ->capture_default_str()
      ->check(CLI::IsMember({"test", "train", "validation"}));
  r->add_option("--first-identity", reg->first_identity, "First identity seed (default: the split's)");
  r->add_option("--count", reg->count, "Pairs, one identity each")->capture_default_str();
  r->add_option("-o,--out", reg->out, "Output .sfd file")->required();
  r->add_option("--previews", reg->previews, "Also write PLY/PNG previews of the first pairs to this directory");
  r->add_option("--preview-count", reg->preview_count, "How many pairs to preview")->capture_default_str();
  r->callback([reg, &exit_code] { exit_code = run_registration(*reg); });

  auto seq = std::make_shared<SequenceArgs>();
  CLI::App* s = gen->add_subcommand("sequences", "Protocol sequences (frame 0 reference, frames 1.. posed)");
  seq->common.add(*s);
  s->add_option("--first-identity", seq->first_identity, "First identity seed")->capture_default_str();
  s->add_option("--count", seq->count, "Sequences, one identity each")->capture_default_str();
  s->add_option("--scan", seq->scan, "Scan index j")->capture_default_str();
  s->add_option("-o,--out", seq->out, "Output .sfd file")->required();
  s->callback([seq, &exit_code] { exit_code = run_sequences(*seq); });

  auto rec = std::make_shared<RecognitionArgs>();
  CLI::App* c = gen->add_subcommand("recognition", "Recognition sets B, C, U (gallery and probe lists) or training");
  rec->common.add(*c);
  c->add_option("--set", rec->set, "B | C | U | train | validation")
      ->capture_default_str()
      ->check(CLI::IsMember({"B", "C", "U", "train", "validation"}));
  c->add_option("-o,--out", rec->out, "Output directory")->capture_default_str();
  c->add_flag("--sequences", rec->sequences, "Also write every entry's 6-frame sequence (.sfd)");
  c->add_option("--first-identity", rec->first_identity, "train/validation: first identity seed (default 0 / 100000)");
  c->add_option("--identities", rec->identities, "train/validation: identities")->capture_default_str();
  c->add_option("--scans", rec->scans, "train/validation: scans per identity")->capture_default_str();
  c->callback([rec, &exit_code] { exit_code = run_recognition(*rec); });
}

}  // namespace sparseface::apps
