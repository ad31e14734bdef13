// PROTOCOLS.md "Sensor: speckle decoding": the decoder and OpenCV's block
// matchers on simulated IR frames of test identities at several distances.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/missed_dots.h"
#include "capture/sensor_config.h"
#include "synth/face_model.h"

namespace sparseface::eval {

struct SensorEvalOptions {
  SensorConfig config;
  std::vector<double> distances_mm{250.0, 300.0, 400.0, 500.0};
  std::uint32_t frames = 100;                // per distance
  std::uint64_t first_identity = 4'000'000;  // the protocol's sensor test seeds
  std::uint32_t calibration_frames = 8;
  bool compare_opencv = true;
  std::string png_dir;  // empty: no images
  bool quiet = false;
};

struct MethodFigures {
  std::string method;
  double median_abs_error_mm = 0, p95_abs_error_mm = 0;
  double decoded_share = 0;  // decoded points / visible dots
  double outlier_share = 0;  // decoded points more than 5 mm off / decoded points
  // Decoded points within 5 mm of the true surface / visible dots: the share
  // of the dots a user gets right. A dense matcher's decoded_share counts
  // every visible dot where it has a disparity, however wrong.
  double within_5mm_share = 0;
  double median_ms = 0, p99_ms = 0;
  std::uint64_t decoded = 0, outliers = 0;
};

struct DistanceFigures {
  double distance_mm = 0;
  double visible_dots_mean = 0;
  std::uint64_t visible = 0;
  MissedDots missed;  // ours: visible dots with no decoded point, and why
  // CRC-32 of the decoded frames' own checksums (SparseFrame::checksum: the
  // header and every point's coordinates, flags and confidence), frame after
  // frame: two builds that print the same value decoded the same bytes (how a
  // speed change is shown to keep the output).
  std::uint32_t decoded_crc32 = 0;
  std::vector<MethodFigures> methods;
};

struct SensorEvalReport {
  std::vector<DistanceFigures> distances;
  std::uint32_t frames = 0;
  std::uint64_t first_identity = 0;
  std::size_t pattern_dots = 0;
};

Result<SensorEvalReport> evaluate_sensor(const FaceModel& model, const SensorEvalOptions& options);
std::string format_table(const SensorEvalReport& report);
std::string format_json(const SensorEvalReport& report, const SensorConfig& config);

}  // namespace sparseface::eval
