#include "apps/cmd_eval.h"

#include <iostream>
#include <memory>

#include "apps/eval_sensor.h"
#include "apps/options.h"

namespace sparseface::apps {
namespace {

struct SensorArgs {
  ModelOption model;
  SensorEvalOptions eval;
  std::string config_path;
  bool json = false;
  bool no_opencv = false;
};

int run_sensor(SensorArgs& a) {
  if (!a.config_path.empty()) {
    auto config = load_sensor_config(a.config_path);
    if (!config) {
      std::cerr << "sparseface eval sensor: " << config.error().message << "\n";
      return kExitFailure;
    }
    a.eval.config = *config;
  }
  a.eval.compare_opencv = !a.no_opencv;
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  auto report = evaluate_sensor(*model, a.eval);
  if (!report) {
    std::cerr << "sparseface eval sensor: " << report.error().message << "\n";
    return kExitFailure;
  }
  std::cout << (a.json ? format_json(*report, a.eval.config) + "\n" : format_table(*report));
  if (!a.eval.png_dir.empty() && !a.json) {
    std::cout << "images: " << a.eval.png_dir << "/sensor_<distance>mm_{ir_dots,decoded_depth}.png\n";
  }
  return kExitOk;
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  CLI::App* eval = app.add_subcommand("eval", "Measure a protocol of PROTOCOLS.md");
  eval->require_subcommand(1);

  auto sensor = std::make_shared<SensorArgs>();
  CLI::App* s = eval->add_subcommand("sensor", "Speckle decoding: our decoder vs OpenCV SGBM/BM on simulated IR frames");
  sensor->model.add(*s);
  s->add_option("--config", sensor->config_path, "Sensor TOML (default: built-in defaults, see config/sensor.toml)");
  s->add_option("--frames", sensor->eval.frames, "Frames per distance")->capture_default_str();
  s->add_option("--distances", sensor->eval.distances_mm, "Distances, mm")->capture_default_str()->delimiter(',');
  s->add_option("--first-identity", sensor->eval.first_identity, "First test identity seed")->capture_default_str();
  s->add_option("--calibration-frames", sensor->eval.calibration_frames, "Reference-plane frames averaged")
      ->capture_default_str();
  s->add_option("--png", sensor->eval.png_dir, "Write an IR frame with its decoded dots and the decoded depth here");
  s->add_flag("--no-opencv", sensor->no_opencv, "Skip the OpenCV comparison");
  s->add_flag("--json", sensor->json, "Print the figures as JSON");
  s->add_flag("-q,--quiet", sensor->eval.quiet, "No progress on stderr");
  s->callback([sensor, &exit_code] { exit_code = run_sensor(*sensor); });
}

}  // namespace sparseface::apps
