// The structured-light module's geometry and photometry: an IR camera and a
// DoE dot projector side by side with a horizontal baseline. Defaults model a
// phone-sized module; config/sensor.toml documents and overrides them.
#pragma once

#include <cstdint>
#include <filesystem>

#include "common/result.h"

namespace sparseface {

struct CameraIntrinsics {
  std::uint32_t width = 640;  // VGA
  std::uint32_t height = 480;
  double focal_px = 554.26;  // 60 degrees horizontal field of view: 320 / tan(30 deg)
  double cx = 319.5;         // principal point; pixel (0, 0) is the centre of the top-left pixel
  double cy = 239.5;
};

struct ProjectorConfig {
  double baseline_mm = 25.0;  // projector centre at (+baseline, 0, 0) in the camera frame, axes parallel
  double focal_px = 554.26;   // the pattern's angular scale, in camera pixels at equal focal length
  // Dots over the camera's view (on a face: bench/README.md, "Accuracy, the sensor protocol").
  std::uint32_t dot_count = 7500;
  std::uint64_t pattern_seed = 0x5eed;  // the DoE's pseudo-random layout
  double min_dot_spacing_px = 5.0;      // the DoE never puts two dots closer (at equal focal length)
};

struct PhotometryConfig {
  std::uint32_t bits_per_pixel = 10;
  double spot_sigma_px = 0.9;            // optics blur + dot size, Gaussian
  double peak_electrons_300mm = 6000.0;  // a dot's total signal on a frontal surface at 300 mm
  double ambient_electrons = 150.0;      // per pixel, per exposure (indoor IR through the band-pass filter)
  double ambient_gradient = 0.3;         // relative left-to-right falloff of the ambient light
  double read_noise_electrons = 6.0;
  double electrons_per_dn = 4.0;  // conversion gain at 10 bits (x4 per DN at 8 bits)
  double albedo = 0.8;            // skin at 850-940 nm
  bool noise = true;              // shot and read noise
};

struct SensorConfig {
  CameraIntrinsics camera;
  ProjectorConfig projector;
  PhotometryConfig photometry;
  double frame_rate_hz = 60.0;
  double reference_distance_mm = 400.0;  // calibration plane
  double min_depth_mm = 200.0;           // decoding range
  double max_depth_mm = 700.0;
};

// Reads a TOML file of overrides (see config/sensor.toml); keys absent keep
// their defaults, unknown keys and wrong types are errors.
Result<SensorConfig> load_sensor_config(const std::filesystem::path& path);

}  // namespace sparseface
