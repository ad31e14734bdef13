#include "apps/cmd_record.h"

#include <iostream>
#include <memory>

#include "apps/options.h"
#include "eval/progress.h"
#include "capture/dot_pattern.h"
#include "capture/sim/sensor_scene.h"
#include "capture/sim/structured_light_simulator.h"
#include "capture/ir_recording.h"
#include "synth/registration_sets.h"

namespace sparseface::apps {
namespace {

struct RecordArgs {
  ModelOption model;
  std::string config_path;
  std::string out;
  std::uint64_t identity = kValidationFirstIdentity;
  std::uint32_t frames = 6;
  double distance_mm = 300.0;
  bool calibration = false;
  bool quiet = false;
};

int run_record(const RecordArgs& a) {
  SensorConfig config;
  if (!a.config_path.empty()) {
    auto loaded = load_sensor_config(a.config_path);
    if (!loaded) {
      std::cerr << "sparseface record: " << loaded.error().message << "\n";
      return kExitFailure;
    }
    config = *loaded;
  }
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model);
  const StructuredLightSimulator sim(config, make_dot_pattern(config));

  // The identity's protocol sequence poses (P = 2), moved to the distance:
  // a burst as the module would capture it.
  const PreparedScan scan = synth.prepare(registration_scan_spec(synth, a.identity, 0));
  ProtocolRng poses(scan_seed(a.identity, 0, static_cast<std::uint32_t>(Purpose::kPoses)));
  ProtocolRng noise(scan_seed(a.identity, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
  auto writer = IrRecordingWriter::create(a.out);
  if (!writer) {
    std::cerr << "sparseface record: " << writer.error().message << "\n";
    return kExitFailure;
  }
  auto frame = std::make_unique<IrFrame>();
  const auto period_ns = static_cast<std::int64_t>(1e9 / config.frame_rate_hz);
  eval::Progress progress("record", a.frames, a.quiet);
  for (std::uint32_t k = 0; k < a.frames; ++k) {
    Status s = ok_status();
    if (a.calibration) {
      s = sim.render_plane(config.reference_distance_mm, noise, *frame);
    } else {
      HeadPose pose = k == 0 ? HeadPose{} : draw_pose(poses, PoseRanges{});
      pose.translation.z() += a.distance_mm - 300.0;
      s = sim.render(posed_mesh(scan.mesh, pose), noise, *frame);
    }
    if (s) {
      frame->sequence_number = k;
      frame->capture_time_ns = k * period_ns;
      s = writer->append(*frame);
    }
    if (!s) {
      std::cerr << "\nsparseface record: " << s.error().message << "\n";
      return kExitFailure;
    }
    progress.update(k + 1);
  }
  if (Status s = writer->close(); !s) {
    std::cerr << "sparseface record: " << s.error().message << "\n";
    return kExitFailure;
  }
  progress.finish();
  std::cout << "wrote " << a.frames << " " << config.camera.width << " x " << config.camera.height << " "
            << config.photometry.bits_per_pixel << "-bit IR frames"
            << (a.calibration ? " of the calibration plane" : " of identity " + std::to_string(a.identity)) << " to "
            << a.out << "\n";
  return kExitOk;
}

}  // namespace

void add_record_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* r = app.add_subcommand("record", "Write simulated IR frames to a recording (for replay)");
  args->model.add(*r);
  r->add_option("--config", args->config_path, "Sensor TOML (default: built-in defaults, see config/sensor.toml)");
  r->add_option("-o,--out", args->out, "Output recording (.sfd)")->required();
  r->add_option("--identity", args->identity, "Identity seed")->capture_default_str();
  r->add_option("--frames", args->frames, "Frames (a burst: frame 0 frontal, then protocol poses)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100000u));
  r->add_option("--distance", args->distance_mm, "Distance of the face's pivot, mm")->capture_default_str();
  r->add_flag("--calibration", args->calibration, "Record the calibration plane instead of a face");
  r->add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  r->callback([args, &exit_code] { exit_code = run_record(*args); });
}

}  // namespace sparseface::apps
