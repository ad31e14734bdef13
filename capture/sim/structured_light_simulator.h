// The simulated DoE structured-light module: an IR camera and a DoE dot
// projector side by side with a horizontal baseline (capture/sensor_config.h).
//
// Geometry: camera at the origin, x right, y down, z forward (mm); pixel
// (u, v) = (f x / z + cx, f y / z + cy), (0, 0) the centre of the top-left
// pixel. The projector centre is L = (baseline, 0, 0) with axes parallel to
// the camera's; dot k travels along L + t (dx, dy, 1), (dx, dy) =
// pattern.directions[k]. Each dot is ray-cast onto the scene; it is
//   lit      when its ray hits a triangle (nearest hit, front or back face);
//   visible  when lit, its hit point P projects inside the image
//            (-0.5 <= u < width - 0.5, likewise v), the camera's ray to P is
//            not blocked (the camera's first hit is no nearer than
//            |P| - 0.5 mm) and the surface faces the camera (outward normal n,
//            counter-clockwise winding: n . (0 - P) > 0) on the side the
//            projector lights (n . (L - P) > 0: a sheet lit from behind shows
//            nothing).
//
// Photometry (PhotometryConfig): a visible dot carries
//   S = peak_electrons_300mm * albedo * cos(emission) * (300 / |P|)^2
// with cos(emission) = n . (0 - P) / |P|: a DoE dot is a beam of fixed power
// that lands whole on the surface whatever its distance and incidence, and a
// Lambertian surface sends a spot's power back by the cosine towards the
// camera, whose aperture takes ~ 1 / |P|^2 of it (the extended-target range
// equation; see dot_signal() for the law this replaced). S is spread as a Gaussian of spot_sigma_px integrated over
// each pixel's area (erf differences, 7 x 7 pixels around the nearest pixel) at its exact sub-pixel projection. Every
// pixel adds ambient_electrons * (1 - ambient_gradient * u / width). With noise on, each pixel draws (in row-major
// order, one pair of normals by Marsaglia's polar method from the rng's uniforms) shot noise N(0, mean) with the result
// clamped at 0 electrons, plus read noise N(0, read^2). DN = electrons / electrons_per_dn
// (/ 4 more at 8 bits), rounded (half up) and clamped to [0, 2^bits - 1].
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "capture/dot_pattern.h"
#include "frames/ir_frame.h"
#include "capture/sensor_config.h"
#include "common/result.h"
#include "common/random.h"
#include "synth/render.h"

namespace sparseface {

struct DotTruth {
  std::uint32_t dot = 0;
  bool lit = false;
  bool visible = false;
  Eigen::Vector3f point = Eigen::Vector3f::Zero();  // where the ray lands (camera frame, mm), when lit
  Eigen::Vector2f pixel = Eigen::Vector2f::Zero();  // its projection (u, v), when lit and in front of the camera
  float signal_electrons = 0.0f;                    // S of a visible dot, 0 otherwise
};

struct SimTruth {
  std::vector<DotTruth> dots;  // one entry per pattern dot, index = dot
};

class StructuredLightSimulator {
 public:
  StructuredLightSimulator(const SensorConfig& config, DotPattern pattern);

  const SensorConfig& config() const { return config_; }
  const DotPattern& pattern() const { return pattern_; }

  // One exposure of `scene` (camera frame). All randomness (the noise) comes
  // from rng: the same rng state gives the same bytes. Header: version, size,
  // bits_per_pixel, valid = 1; sequence_number, capture_time_ns and
  // sensor_id are 0 for the caller to set. Errors (bad config, a triangle
  // index out of range) leave out.valid = 0.
  Status render(const RenderMesh& scene, ProtocolRng& rng, IrFrame& out, SimTruth* truth = nullptr) const;

  // The calibration target: a frontal plane z = distance_mm covering the
  // whole view (albedo 1.0), computed exactly rather than ray-cast.
  Status render_plane(double distance_mm, ProtocolRng& rng, IrFrame& out, SimTruth* truth = nullptr) const;

 private:
  Status check_config() const;
  // Projection of a camera-frame point, (u, v).
  Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  bool inside_image(const Eigen::Vector2d& pixel) const;
  // Deposits the visible dots, adds ambient and noise, quantises into out.
  void expose(const std::vector<DotTruth>& dots, const std::vector<Eigen::Vector2d>& pixels, ProtocolRng& rng,
              IrFrame& out) const;

  SensorConfig config_;
  DotPattern pattern_;
};

}  // namespace sparseface
