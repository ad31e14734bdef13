#include "capture/sim/structured_light_simulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "capture/sim/ray_caster.h"

namespace sparseface {
namespace {

constexpr double kReferenceDistance = 300.0;  // mm: peak_electrons_300mm is the signal there

// A DoE dot is a narrow beam of fixed power: however far the surface, the
// whole beam lands on it (the spot grows with distance, its irradiance falls,
// its power does not), so neither the distance nor the angle of incidence
// changes what the surface receives. A Lambertian surface sends it back as
// cos(emission) / pi per steradian, the emission angle being the one towards
// the camera, and the camera's aperture takes a solid angle ~ 1/d^2 of it:
// the extended-target range equation, signal ~ cos(emission) / d_camera^2.
// `gain` is the signal of a frontal spot at 300 mm. (An earlier version also
// divided by d_projector^2, as for a point source lighting a surface: the
// flood illuminator's law, not a dot projector's; it made dots at 500 mm 2.8x
// too dim. It also used the cosine of the incidence, which differs from the
// emission's by up to the baseline's parallax, ~5 degrees at 300 mm, and so by
// up to 2x at grazing angles.)
double dot_signal(double gain, double cos_emission, double camera_distance) {
  const double rc = kReferenceDistance / camera_distance;
  return gain * cos_emission * rc * rc;
}
constexpr double kOcclusionTolerance = 0.5;  // mm: the camera's first hit may be this much nearer than P
constexpr int kSpotRadius = 3;               // 7 x 7 pixel footprint

Error invalid(std::string message) { return Error{ErrorCode::kInvalidArgument, std::move(message)}; }

}  // namespace

StructuredLightSimulator::StructuredLightSimulator(const SensorConfig& config, DotPattern pattern)
    : config_(config), pattern_(std::move(pattern)) {}

Status StructuredLightSimulator::check_config() const {
  const CameraIntrinsics& cam = config_.camera;
  const PhotometryConfig& ph = config_.photometry;
  if (cam.width == 0 || cam.height == 0 || cam.width > kIrFrameMaxWidth || cam.height > kIrFrameMaxHeight) {
    return invalid("simulator: image size " + std::to_string(cam.width) + " x " + std::to_string(cam.height) +
                   " outside the IrFrame's capacity");
  }
  if (!(cam.focal_px > 0.0) || !std::isfinite(cam.cx) || !std::isfinite(cam.cy)) {
    return invalid("simulator: camera focal length must be positive and the principal point finite");
  }
  if (!std::isfinite(config_.projector.baseline_mm)) return invalid("simulator: baseline must be finite");
  if (ph.bits_per_pixel != 8 && ph.bits_per_pixel != 10) {
    return invalid("simulator: bits_per_pixel must be 8 or 10, not " + std::to_string(ph.bits_per_pixel));
  }
  if (!(ph.spot_sigma_px > 0.0) || !(ph.electrons_per_dn > 0.0) || !(ph.peak_electrons_300mm >= 0.0) ||
      !(ph.ambient_electrons >= 0.0) || !(ph.read_noise_electrons >= 0.0) || !(ph.albedo >= 0.0) ||
      !std::isfinite(ph.ambient_gradient)) {
    return invalid(
        "simulator: photometry out of range (spot sigma and gain > 0; signal, ambient, read noise, "
        "albedo >= 0)");
  }
  return ok_status();
}

Eigen::Vector2d StructuredLightSimulator::project(const Eigen::Vector3d& p) const {
  const CameraIntrinsics& cam = config_.camera;
  return {cam.focal_px * p.x() / p.z() + cam.cx, cam.focal_px * p.y() / p.z() + cam.cy};
}

bool StructuredLightSimulator::inside_image(const Eigen::Vector2d& pixel) const {
  const CameraIntrinsics& cam = config_.camera;
  return pixel.x() >= -0.5 && pixel.x() < static_cast<double>(cam.width) - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < static_cast<double>(cam.height) - 0.5;
}

Status StructuredLightSimulator::render(const RenderMesh& scene, ProtocolRng& rng, IrFrame& out,
                                        SimTruth* truth) const {
  out.valid = 0;
  if (Status s = check_config(); !s) return s;
  for (const auto& tri : scene.triangles) {
    for (std::uint32_t index : tri) {
      if (index >= scene.vertices.size()) {
        return invalid("simulator: triangle vertex index " + std::to_string(index) + " out of range (" +
                       std::to_string(scene.vertices.size()) + " vertices)");
      }
    }
  }

  const Eigen::Vector3d projector(config_.projector.baseline_mm, 0.0, 0.0);
  const RayCaster from_projector(scene, projector);
  const RayCaster from_camera(scene, Eigen::Vector3d::Zero());
  const PhotometryConfig& ph = config_.photometry;
  const double gain = ph.peak_electrons_300mm * ph.albedo;

  std::vector<DotTruth> dots(pattern_.directions.size());
  std::vector<Eigen::Vector2d> pixels(dots.size(), Eigen::Vector2d::Zero());
  for (std::size_t k = 0; k < dots.size(); ++k) {
    DotTruth& dot = dots[k];
    dot.dot = static_cast<std::uint32_t>(k);
    const Eigen::Vector2d& d = pattern_.directions[k];
    const auto hit = from_projector.cast(Eigen::Vector3d(d.x(), d.y(), 1.0));
    if (!hit) continue;
    dot.lit = true;
    const Eigen::Vector3d& p = hit->point;
    dot.point = p.cast<float>();
    if (!(p.z() > 0.0)) continue;  // behind the camera: no projection
    pixels[k] = project(p);
    dot.pixel = pixels[k].cast<float>();
    if (!inside_image(pixels[k])) continue;

    const auto& tri = scene.triangles[hit->triangle];
    const Eigen::Vector3d a = scene.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = scene.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = scene.vertices[tri[2]].cast<double>();
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double area2 = cross.norm();
    if (!(area2 > 0.0)) continue;
    const Eigen::Vector3d normal = cross / area2;  // outward (counter-clockwise from outside)
    const Eigen::Vector3d to_projector = (projector - p) / hit->distance;
    const double camera_distance = p.norm();
    const double cos_incidence = normal.dot(to_projector);
    const double cos_emission = normal.dot(-p) / camera_distance;
    if (!(cos_incidence > 0.0) || !(cos_emission > 0.0)) continue;  // not the lit side facing the camera
    const auto blocker = from_camera.cast(p);
    if (blocker && blocker->distance < camera_distance - kOcclusionTolerance) continue;

    dot.visible = true;
    dot.signal_electrons = static_cast<float>(dot_signal(gain, cos_emission, camera_distance));
  }

  expose(dots, pixels, rng, out);
  if (truth != nullptr) truth->dots = std::move(dots);
  return ok_status();
}

Status StructuredLightSimulator::render_plane(double distance_mm, ProtocolRng& rng, IrFrame& out,
                                              SimTruth* truth) const {
  out.valid = 0;
  if (Status s = check_config(); !s) return s;
  if (!(distance_mm > 0.0) || !std::isfinite(distance_mm)) {
    return invalid("simulator: calibration plane distance must be positive, not " + std::to_string(distance_mm));
  }
  const double baseline = config_.projector.baseline_mm;
  const double z = distance_mm;
  const double gain = config_.photometry.peak_electrons_300mm;  // the target's albedo is 1

  std::vector<DotTruth> dots(pattern_.directions.size());
  std::vector<Eigen::Vector2d> pixels(dots.size(), Eigen::Vector2d::Zero());
  for (std::size_t k = 0; k < dots.size(); ++k) {
    DotTruth& dot = dots[k];
    dot.dot = static_cast<std::uint32_t>(k);
    const Eigen::Vector2d& d = pattern_.directions[k];
    // L + t (dx, dy, 1) meets z = Z at t = Z; normal (0, 0, -1) faces both
    // centres, nothing occludes a plane.
    const Eigen::Vector3d p(baseline + z * d.x(), z * d.y(), z);
    dot.lit = true;
    dot.point = p.cast<float>();
    pixels[k] = project(p);
    dot.pixel = pixels[k].cast<float>();
    if (!inside_image(pixels[k])) continue;
    dot.visible = true;
    const double camera_distance = p.norm();
    const double cos_emission = z / camera_distance;  // the plane's normal is the optical axis
    dot.signal_electrons = static_cast<float>(dot_signal(gain, cos_emission, camera_distance));
  }

  expose(dots, pixels, rng, out);
  if (truth != nullptr) truth->dots = std::move(dots);
  return ok_status();
}

void StructuredLightSimulator::expose(const std::vector<DotTruth>& dots, const std::vector<Eigen::Vector2d>& pixels,
                                      ProtocolRng& rng, IrFrame& out) const {
  const CameraIntrinsics& cam = config_.camera;
  const PhotometryConfig& ph = config_.photometry;
  const int width = static_cast<int>(cam.width), height = static_cast<int>(cam.height);
  std::vector<float> signal(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);

  // Spots: the Gaussian's integral over pixel x, [x - 0.5, x + 0.5], is
  // Phi((x + 0.5 - u) / sigma) - Phi((x - 0.5 - u) / sigma), separable in x and y.
  const double erf_scale = 1.0 / (ph.spot_sigma_px * std::numbers::sqrt2);
  constexpr int kSide = 2 * kSpotRadius + 1;
  for (std::size_t k = 0; k < dots.size(); ++k) {
    if (!dots[k].visible) continue;
    const double u = pixels[k].x(), v = pixels[k].y();
    const int i0 = static_cast<int>(std::lround(u)), j0 = static_cast<int>(std::lround(v));
    std::array<double, kSide + 1> ex{}, ey{};
    for (int m = 0; m <= kSide; ++m) {
      ex[m] = 0.5 * std::erf((i0 - kSpotRadius - 0.5 + m - u) * erf_scale);
      ey[m] = 0.5 * std::erf((j0 - kSpotRadius - 0.5 + m - v) * erf_scale);
    }
    const double s = dots[k].signal_electrons;
    for (int b = 0; b < kSide; ++b) {
      const int y = j0 - kSpotRadius + b;
      if (y < 0 || y >= height) continue;
      const double wy = s * (ey[b + 1] - ey[b]);
      float* row = signal.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
      for (int a = 0; a < kSide; ++a) {
        const int x = i0 - kSpotRadius + a;
        if (x < 0 || x >= width) continue;
        row[x] += static_cast<float>(wy * (ex[a + 1] - ex[a]));
      }
    }
  }

  // Ambient per column, then noise and quantisation, row-major: the noise of
  // pixel (x, y) comes from the generator's draws in that order, so one
  // generator state gives one frame.
  std::vector<double> ambient(static_cast<std::size_t>(width));
  for (int x = 0; x < width; ++x) {
    ambient[x] = ph.ambient_electrons * (1.0 - ph.ambient_gradient * (static_cast<double>(x) / width));
  }
  const double dn_per_electron = 1.0 / (ph.electrons_per_dn * (ph.bits_per_pixel == 8 ? 4.0 : 1.0));
  const double max_dn = static_cast<double>((1u << ph.bits_per_pixel) - 1);
  const double read = ph.read_noise_electrons;
  for (int y = 0; y < height; ++y) {
    const float* row = signal.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
    std::uint16_t* dst = out.pixels + static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
    for (int x = 0; x < width; ++x) {
      const double mean = std::max(0.0, ambient[x] + static_cast<double>(row[x]));
      double electrons = mean;
      if (ph.noise) {
        // One pair of standard normals by Marsaglia's polar method (no
        // trigonometry: this loop is most of a frame's time): the first for
        // the shot noise, the second for the read noise.
        double a, b, r2;
        do {
          a = 2.0 * rng.uniform() - 1.0;
          b = 2.0 * rng.uniform() - 1.0;
          r2 = a * a + b * b;
        } while (r2 >= 1.0 || r2 == 0.0);
        const double scale = std::sqrt(-2.0 * std::log(r2) / r2);
        electrons = std::max(0.0, mean + std::sqrt(mean) * (a * scale)) + read * (b * scale);
      }
      // Round half up and clamp (electrons may be negative after read noise).
      const double scaled = std::max(0.0, electrons * dn_per_electron + 0.5);
      const double dn = std::min(std::floor(scaled), max_dn);
      dst[x] = static_cast<std::uint16_t>(dn);
    }
  }

  set_ir_frame_header(out, cam.width, cam.height, ph.bits_per_pixel);
  out.valid = 1;
}

}  // namespace sparseface
