// PROTOCOLS.md "Registration" (the paper's Tables 2 and 3): every
// registration method on the standard or difficult set, side by side.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "eval/plot.h"
#include "eval/registration_methods.h"
#include "capture/sensor_config.h"
#include "synth/face_model.h"
#include "synth/registration_sets.h"
#include "synth/synthesizer.h"

namespace sparseface::eval {

struct RegistrationEvalOptions {
  RegistrationSet set = RegistrationSet::kStandard;
  std::uint32_t pairs = kRegistrationSetPairs;
  std::uint32_t first_pair = 0;  // pair k is identity first_identity(set) + k
  // Instead of the set's test identities (validation: 100,000..199,999,
  // for choosing thresholds without touching test seeds).
  std::optional<std::uint64_t> first_identity;
  SynthOptions synth;
  RegistrationProtocol protocol;
  // The frames: the protocol's sampled ones, or IR frames of the same faces
  // and poses from the structured-light simulator, decoded
  // (capture/sim/decoded_pairs.h) with this sensor.
  bool decoded_frames = false;
  SensorConfig sensor;
  std::string png_dir;  // empty: no plot
  bool quiet = false;
};

inline constexpr double kFailureRotationDeg = 5.0;
inline constexpr double kFailureTranslationMm = 5.0;

struct RegistrationFigures {
  std::string method;
  // Over the pairs the method answered (an error is a failure with no error figures).
  std::vector<double> rotation_errors_deg;
  std::vector<double> translation_errors_mm;
  double rotation_mean = 0, rotation_median = 0, rotation_p95 = 0;
  double translation_mean = 0, translation_median = 0, translation_p95 = 0;
  std::uint32_t failures = 0;  // > 5 degrees or > 5 mm, or an error
  std::uint32_t errors = 0;    // the method returned an error
  double failure_rate = 0;
  double time_mean_ms = 0, time_median_ms = 0;
};

struct RegistrationEvalReport {
  RegistrationSet set = RegistrationSet::kStandard;
  std::uint32_t pairs = 0;
  std::uint64_t first_identity = 0;
  double truth_angle_median_deg = 0;  // median relative rotation of the pairs
  bool decoded_frames = false;
  double points_per_frame = 0;       // mean over sources and targets
  std::uint64_t frames_decoded = 0;  // IR frames the speckle decoder produced (2 a pair when decoded_frames)
  std::vector<RegistrationFigures> methods;
};

Result<RegistrationEvalReport> evaluate_registration(const FaceModel& model, const RegistrationEvalOptions& options,
                                                     std::vector<std::unique_ptr<RegistrationMethod>>& methods);
std::string format_table(const RegistrationEvalReport& report);
std::string format_json(const RegistrationEvalReport& report);
// The error distributions as CDF curves, one per method, named in the
// legend: rotation on the left, translation on the right.
LineFigure registration_figure(const RegistrationEvalReport& report);
Status write_registration_png(const std::string& path, const RegistrationEvalReport& report);

}  // namespace sparseface::eval
