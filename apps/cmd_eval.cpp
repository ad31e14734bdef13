#include "apps/cmd_eval.h"

#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>

#include "eval/eval_registration.h"
#include "eval/eval_sensor.h"
#include "apps/options.h"
#include "eval/registration_methods.h"

namespace sparseface::apps {
namespace {

struct SensorArgs {
  ModelOption model;
  eval::SensorEvalOptions eval;
  std::string config_path;
  bool json = false;
  bool no_opencv = false;
};

// A --config / --sensor-config file over the built-in sensor defaults; an
// empty path keeps them. False (and a message naming `tool`) on a bad file.
bool apply_sensor_config(const std::string& path, const char* tool, SensorConfig& config) {
  if (path.empty()) return true;
  auto loaded = load_sensor_config(path);
  if (!loaded) {
    std::cerr << tool << ": " << loaded.error().message << "\n";
    return false;
  }
  config = *loaded;
  return true;
}

int run_sensor(SensorArgs& a) {
  if (!apply_sensor_config(a.config_path, "sparseface eval sensor", a.eval.config)) return kExitFailure;
  a.eval.compare_opencv = !a.no_opencv;
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  auto report = eval::evaluate_sensor(*model, a.eval);
  if (!report) {
    std::cerr << "sparseface eval sensor: " << report.error().message << "\n";
    return kExitFailure;
  }
  std::cout << (a.json ? eval::format_json(*report, a.eval.config) + "\n" : eval::format_table(*report));
  if (!a.eval.png_dir.empty() && !a.json) {
    std::cout << "images: " << a.eval.png_dir << "/sensor_<distance>mm_{ir_dots,decoded_depth}.png\n";
  }
  return kExitOk;
}

struct RegistrationArgs {
  ModelOption model;
  ProtocolOptions protocol;
  eval::RegistrationEvalOptions eval;
  std::string set = "standard";
  std::vector<std::string> methods;
  bool json = false;
  bool list_methods = false;
  std::string drnet_model = eval::default_drnet_model().string();
  std::optional<std::uint64_t> first_identity;
  std::optional<std::uint32_t> refine_iterations;
  std::optional<float> refine_distance_mm;
  std::string refine_search;
  std::string frames = "sampled";
  std::string sensor_config;
};

int run_registration(RegistrationArgs& a) {
  if (a.list_methods) {
    for (const eval::RegistrationMethodEntry& e : eval::registration_methods())
      std::cout << e.name << "  " << e.description << "\n";
    return kExitOk;
  }
  if (a.first_identity) a.eval.first_identity = a.first_identity;
  a.eval.decoded_frames = a.frames == "decoded";
  if (!apply_sensor_config(a.sensor_config, "sparseface eval registration", a.eval.sensor)) return kExitFailure;
  eval::MethodContext context{a.drnet_model, a.refine_iterations, a.refine_distance_mm, {}};
  if (!a.refine_search.empty()) context.refine_grid = a.refine_search == "grid";
  auto methods = eval::make_registration_methods(a.methods, context);
  if (!methods) {
    std::cerr << "sparseface eval registration: " << methods.error().message << "\n";
    // A name this build does not have is a bad command line; a known method
    // that cannot be made (its --drnet-model missing or damaged) is a failed job.
    const auto known = [](const std::string& name) {
      for (const eval::RegistrationMethodEntry& e : eval::registration_methods()) {
        if (e.name == name) return true;
      }
      return false;
    };
    return std::all_of(a.methods.begin(), a.methods.end(), known) ? kExitFailure : kExitUsage;
  }
  a.eval.set = *parse_registration_set(a.set);
  a.eval.synth = a.protocol.synth;
  a.eval.protocol = a.protocol.registration;
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  auto report = eval::evaluate_registration(*model, a.eval, *methods);
  if (!report) {
    std::cerr << "sparseface eval registration: " << report.error().message << "\n";
    return kExitFailure;
  }
  std::cout << (a.json ? eval::format_json(*report) + "\n" : eval::format_table(*report));
  if (!a.eval.png_dir.empty() && !a.json) {
    std::cout << "image: " << a.eval.png_dir << "/registration_" << a.set
              << "_cdf.png (CDF of the rotation and translation errors, one curve per method)\n";
  }
  return kExitOk;
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  CLI::App* eval = app.add_subcommand("eval", "Measure a protocol of PROTOCOLS.md");
  eval->require_subcommand(1);

  auto sensor = std::make_shared<SensorArgs>();
  CLI::App* s =
      eval->add_subcommand("sensor", "Speckle decoding: our decoder vs OpenCV SGBM/BM on simulated IR frames");
  sensor->model.add(*s);
  s->add_option("--config", sensor->config_path, "Sensor TOML (default: built-in defaults, see config/sensor.toml)");
  s->add_option("--frames", sensor->eval.frames, "Frames per distance")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1'000'000u));
  // In front of the camera; the decoder's range is far narrower (config/sensor.toml),
  // and a distance outside it is measured, not refused: its misses say why.
  s->add_option("--distances", sensor->eval.distances_mm, "Distances of the nose tip, mm, each in [10, 10000]")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::Range(10.0, 10000.0));
  s->add_option("--first-identity", sensor->eval.first_identity, "First test identity seed")->capture_default_str();
  s->add_option("--calibration-frames", sensor->eval.calibration_frames, "Reference-plane frames averaged")
      ->capture_default_str();
  s->add_option("--png", sensor->eval.png_dir, "Write an IR frame with its decoded dots and the decoded depth here");
  s->add_flag("--no-opencv", sensor->no_opencv, "Skip the OpenCV comparison");
  s->add_flag("--json", sensor->json, "Print the figures as JSON");
  s->add_flag("-q,--quiet", sensor->eval.quiet, "No progress on stderr");
  s->callback([sensor, &exit_code] { exit_code = run_sensor(*sensor); });

  auto reg = std::make_shared<RegistrationArgs>();
  CLI::App* r = eval->add_subcommand(
      "registration", "Registration (Tables 2 and 3): every method on the standard or difficult set, side by side");
  reg->model.add(*r);
  reg->protocol.add(*r);
  r->add_option("--set", reg->set, "standard | difficult")
      ->capture_default_str()
      ->check(CLI::IsMember({"standard", "difficult"}));
  r->add_option("--pairs", reg->eval.pairs, "Pairs, one identity each")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1'000'000u));
  r->add_option("--first-pair", reg->eval.first_pair, "Skip this many pairs of the set")->capture_default_str();
  r->add_option("--methods", reg->methods, "Comma-separated methods (default: all; see --list-methods)")
      ->delimiter(',');
  r->add_flag("--list-methods", reg->list_methods, "List the methods this build has and exit");
  r->add_option("--drnet-model", reg->drnet_model, "DRNet model file (nn/ format with an int8 section)")
      ->capture_default_str();
  r->add_option("--refine-iterations", reg->refine_iterations, "DRNet methods' ICP refinement: most iterations");
  r->add_option("--refine-distance", reg->refine_distance_mm,
                "DRNet methods' ICP refinement: correspondence reach, mm");
  r->add_option("--refine-search", reg->refine_search, "DRNet methods' ICP refinement: kdtree | grid")
      ->check(CLI::IsMember({"kdtree", "grid"}));
  r->add_option("--first-identity", reg->first_identity,
                "Pairs from this identity seed on instead of the set's test seeds (validation: 100000..199999)");
  r->add_option("--frame-source", reg->frames,
                "sampled: the protocol's frames (the paper's); decoded: IR frames of the same faces and poses from "
                "the structured-light simulator, decoded by the speckle decoder")
      ->capture_default_str()
      ->check(CLI::IsMember({"sampled", "decoded"}));
  r->add_option("--sensor-config", reg->sensor_config,
                "Sensor TOML for --frame-source decoded (default: built-in, see config/sensor.toml)");
  r->add_option("--png", reg->eval.png_dir, "Write the error distributions (CDF curves) as a PNG here");
  r->add_flag("--json", reg->json, "Print the figures as JSON");
  r->add_flag("-q,--quiet", reg->eval.quiet, "No progress on stderr");
  r->callback([reg, &exit_code] { exit_code = run_registration(*reg); });

  add_eval_recognition_command(*eval, exit_code);
  add_eval_unlock_command(*eval, exit_code);
}

}  // namespace sparseface::apps
