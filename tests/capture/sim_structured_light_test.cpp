// The simulated structured-light module against ground truth it cannot fake:
// exact plane geometry, hand-built occlusion, photometric laws and noise
// statistics, on the module's default configuration and a real face mesh.
#include "capture/sim/structured_light_simulator.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "capture/sim/ray_caster.h"
#include "synth/face_model.h"
#include "synth/occluders.h"
#include "synth/synthesizer.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

using testing::face_model;

// The face of identity_seed at the standard pose (nose tip at (0, 0, 300)),
// turned by yaw about the pivot and moved by dz.
RenderMesh face_mesh(std::uint64_t identity_seed, double yaw_deg = 0.0, double dz = 0.0) {
  const FaceSynthesizer synth(face_model());
  ScanSpec spec;
  spec.identity_seed = identity_seed;
  RenderMesh mesh = synth.prepare(spec).mesh;
  HeadPose pose;
  pose.euler.yaw = yaw_deg;
  pose.translation = Eigen::Vector3d(0.0, 0.0, dz);
  const Eigen::Matrix3f r = pose.rotation().matrix().cast<float>();
  const Eigen::Vector3f pivot = kPosePivot.cast<float>();
  const Eigen::Vector3f t = pose.translation.cast<float>();
  for (Eigen::Vector3f& v : mesh.vertices) v = r * (v - pivot) + pivot + t;
  return mesh;
}

// A square facing the camera (outward normal towards the origin), centred at
// `centre`, rotated about y by yaw_deg, split into two triangles.
void add_quad(RenderMesh& mesh, const Eigen::Vector3d& centre, double half, double yaw_deg = 0.0) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  for (const auto& [x, y] : {std::pair{-half, -half}, {half, -half}, {half, half}, {-half, half}}) {
    mesh.vertices.push_back((centre + r * Eigen::Vector3d(x, y, 0.0)).cast<float>());
  }
  // (b - a) x (c - a) for (-,-), (+,-), (+,+) is +z (away from the camera):
  // reverse the winding so the outward normal is -z.
  mesh.triangles.push_back({base, base + 2, base + 1});
  mesh.triangles.push_back({base, base + 3, base + 2});
  mesh.surface.insert(mesh.surface.end(), 2, Surface::kFace);
}

void add_mesh(RenderMesh& mesh, const TriangleMesh& part) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (const auto& t : part.triangles) mesh.triangles.push_back({base + t[0], base + t[1], base + t[2]});
  mesh.surface.insert(mesh.surface.end(), part.triangles.size(), Surface::kOccluder);
}

// Noise off, and half the shipped dot density (3,600 dots over the view) so
// that enough spots are isolated for the centroid checks.
SensorConfig noise_free() {
  SensorConfig config;
  config.photometry.noise = false;
  config.projector.dot_count = 3600;
  return config;
}

std::unique_ptr<IrFrame> new_frame() { return std::make_unique<IrFrame>(); }

double ambient_dn(const SensorConfig& c, std::uint32_t x) {
  const PhotometryConfig& p = c.photometry;
  const double e = p.ambient_electrons * (1.0 - p.ambient_gradient * x / c.camera.width);
  return e / p.electrons_per_dn / (p.bits_per_pixel == 8 ? 4.0 : 1.0);
}

struct Counts {
  int lit = 0, visible = 0;
};
Counts count(const SimTruth& truth) {
  Counts c;
  for (const DotTruth& d : truth.dots) {
    c.lit += d.lit;
    c.visible += d.visible;
  }
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// ---------------------------------------------------------------- the plane

TEST(SimPlane, EveryDotLiesOnThePlaneAndObeysTheDisparityFormula) {
  const SensorConfig config = noise_free();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  const double f = config.camera.focal_px, b = config.projector.baseline_mm;
  auto frame = new_frame();
  for (double z : {config.min_depth_mm, config.reference_distance_mm, config.max_depth_mm}) {
    ProtocolRng rng(1);
    SimTruth truth;
    ASSERT_TRUE(sim.render_plane(z, rng, *frame, &truth).ok());
    ASSERT_EQ(truth.dots.size(), sim.pattern().directions.size());
    int visible = 0;
    for (const DotTruth& dot : truth.dots) {
      ASSERT_TRUE(dot.lit);
      const Eigen::Vector2d& d = sim.pattern().directions[dot.dot];
      EXPECT_EQ(dot.point.z(), static_cast<float>(z));
      EXPECT_EQ(dot.point.x(), static_cast<float>(b + z * d.x()));
      // u = f dx + cx + f B / Z, v = f dy + cy: the stored float is that
      // double (computed as f x / z + cx) rounded, so within 1e-6 px plus
      // half a float ulp.
      const double u = f * d.x() + config.camera.cx + f * b / z;
      const double v = f * d.y() + config.camera.cy;
      EXPECT_LE(std::abs(double{dot.pixel.x()} - u),
                1e-6 + 0.5 * std::abs(u) * double{std::numeric_limits<float>::epsilon()});
      EXPECT_LE(std::abs(double{dot.pixel.y()} - v),
                1e-6 + 0.5 * std::abs(v) * double{std::numeric_limits<float>::epsilon()});
      const bool inside = u >= -0.5 && u < config.camera.width - 0.5 && v >= -0.5 && v < config.camera.height - 0.5;
      EXPECT_EQ(dot.visible, inside);
      visible += dot.visible;
    }
    // The pattern covers the whole image at every depth of the range: about
    // dot_count dots in view.
    EXPECT_NEAR(visible, config.projector.dot_count, 0.1 * config.projector.dot_count) << "z = " << z;
  }
}

TEST(SimPlane, RayCastPlaneEqualsTheExactCalibrationPlane) {
  // render() on a two-triangle wall must give what render_plane() computes
  // in closed form (albedo 1 for both).
  SensorConfig config = noise_free();
  config.photometry.albedo = 1.0;
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  const double z = config.reference_distance_mm;
  RenderMesh wall;
  add_quad(wall, Eigen::Vector3d(0.0, 0.0, z), 2.0 * z);
  auto a = new_frame(), b = new_frame();
  ProtocolRng rng_a(3), rng_b(3);
  SimTruth ta, tb;
  ASSERT_TRUE(sim.render(wall, rng_a, *a, &ta).ok());
  ASSERT_TRUE(sim.render_plane(z, rng_b, *b, &tb).ok());
  ASSERT_EQ(ta.dots.size(), tb.dots.size());
  for (std::size_t k = 0; k < ta.dots.size(); ++k) {
    EXPECT_EQ(ta.dots[k].lit, tb.dots[k].lit);
    EXPECT_EQ(ta.dots[k].visible, tb.dots[k].visible);
    EXPECT_LT((ta.dots[k].point - tb.dots[k].point).norm(), 1e-3f);
    EXPECT_LT((ta.dots[k].pixel - tb.dots[k].pixel).norm(), 1e-4f);
    EXPECT_NEAR(ta.dots[k].signal_electrons, tb.dots[k].signal_electrons, 1e-3 * double{tb.dots[k].signal_electrons});
  }
  int max_diff = 0;
  for (std::size_t i = 0; i < std::size_t{a->width} * a->height; ++i) {
    max_diff = std::max(max_diff, std::abs(int{a->pixels[i]} - int{b->pixels[i]}));
  }
  EXPECT_LE(max_diff, 1);
}

// Brightness centroids of isolated spots (no other visible dot within 8 px)
// in a noise-free frame, ambient removed, over the 7 x 7 footprint.
struct CentroidStats {
  int spots = 0;
  double mean_error = 0.0, max_error = 0.0, mean_flux_ratio = 0.0;
};
CentroidStats spot_centroids(const SensorConfig& config, const IrFrame& frame, const SimTruth& truth) {
  const double dn_per_e = 1.0 / config.photometry.electrons_per_dn / (frame.bits_per_pixel == 8 ? 4.0 : 1.0);
  std::vector<const DotTruth*> visible;
  for (const DotTruth& d : truth.dots) {
    if (d.visible) visible.push_back(&d);
  }
  // Sorted by u, so that a dot's neighbours within 8 px are a short run.
  std::sort(visible.begin(), visible.end(),
            [](const DotTruth* a, const DotTruth* b) { return a->pixel.x() < b->pixel.x(); });
  CentroidStats s;
  for (std::size_t i = 0; i < visible.size(); ++i) {
    const DotTruth* d = visible[i];
    bool isolated = true;
    for (std::size_t j = i; j-- > 0 && d->pixel.x() - visible[j]->pixel.x() < 8.0f;) {
      if ((visible[j]->pixel - d->pixel).norm() < 8.0f) isolated = false;
    }
    for (std::size_t j = i + 1; j < visible.size() && visible[j]->pixel.x() - d->pixel.x() < 8.0f; ++j) {
      if ((visible[j]->pixel - d->pixel).norm() < 8.0f) isolated = false;
    }
    if (!isolated) continue;
    const int i0 = static_cast<int>(std::lround(d->pixel.x())), j0 = static_cast<int>(std::lround(d->pixel.y()));
    if (i0 < 3 || j0 < 3 || i0 + 3 >= static_cast<int>(frame.width) || j0 + 3 >= static_cast<int>(frame.height))
      continue;
    double sum = 0.0, sx = 0.0, sy = 0.0;
    for (int y = j0 - 3; y <= j0 + 3; ++y) {
      for (int x = i0 - 3; x <= i0 + 3; ++x) {
        const double w = frame.at(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y)) -
                         ambient_dn(config, static_cast<std::uint32_t>(x));
        sum += w;
        sx += w * x;
        sy += w * y;
      }
    }
    const double err = std::hypot(sx / sum - double{d->pixel.x()}, sy / sum - double{d->pixel.y()});
    ++s.spots;
    s.mean_error += err;
    s.max_error = std::max(s.max_error, err);
    s.mean_flux_ratio += sum / (double{d->signal_electrons} * dn_per_e);
  }
  if (s.spots > 0) {
    s.mean_error /= s.spots;
    s.mean_flux_ratio /= s.spots;
  }
  return s;
}

// A photometry whose 10-bit quantisation is negligible for centroids: no
// ambient, 0.5 e-/DN, the brightest spot's peak pixel still below 1023 DN at
// 400 mm and beyond.
SensorConfig fine_quantisation() {
  SensorConfig config = noise_free();
  config.photometry.ambient_electrons = 0.0;
  config.photometry.electrons_per_dn = 0.5;
  return config;
}

TEST(SimPlane, IsolatedSpotCentroidsMatchTruthPixels) {
  // Placement: with quantisation out of the way the spots sit at their exact
  // sub-pixel projections at every depth.
  {
    const SensorConfig config = fine_quantisation();
    const StructuredLightSimulator sim(config, make_dot_pattern(config));
    auto frame = new_frame();
    for (double z : {400.0, 500.0, 700.0}) {
      ProtocolRng rng(5);
      SimTruth truth;
      ASSERT_TRUE(sim.render_plane(z, rng, *frame, &truth).ok());
      const CentroidStats s = spot_centroids(config, *frame, truth);
      std::printf("[ SimPlane ] fine DN, z = %.0f mm: %d isolated spots, centroid error mean %.4f px, max %.4f px\n", z,
                  s.spots, s.mean_error, s.max_error);
      EXPECT_GT(s.spots, 200);
      EXPECT_LT(s.max_error, 0.05);
      EXPECT_NEAR(s.mean_flux_ratio, 1.0, 0.01);  // the 7 x 7 footprint holds essentially the whole spot
    }
  }
  // The default module (4 e-/DN, 150 e- ambient): at 300 mm every isolated
  // spot is within 0.05 px; further away dim spots (a few hundred e-, tens
  // of DN) are limited by rounding, not by placement.
  const SensorConfig config = noise_free();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  auto frame = new_frame();
  for (double z : {300.0, config.reference_distance_mm, 600.0}) {
    ProtocolRng rng(5);
    SimTruth truth;
    ASSERT_TRUE(sim.render_plane(z, rng, *frame, &truth).ok());
    const CentroidStats s = spot_centroids(config, *frame, truth);
    std::printf("[ SimPlane ] default, z = %.0f mm: %d isolated spots, centroid error mean %.4f px, max %.4f px\n", z,
                s.spots, s.mean_error, s.max_error);
    EXPECT_GT(s.spots, 200);
    if (z == 300.0) {
      EXPECT_LT(s.max_error, 0.05);
    }
    EXPECT_LT(s.mean_error, z <= 400.0 ? 0.05 : 0.15);
  }
}

// ---------------------------------------------------------------- the face

// Visible dots on a frontal face at 300 mm, against the face's own image
// area (a dense z-buffer render at the module's focal length): the pattern is
// uniform, so the face collects the same share of dots as of pixels.
void expect_face_dot_count(const SensorConfig& config, std::vector<double>& visible_out) {
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  auto frame = new_frame();
  ProtocolRng plane_rng(0);
  SimTruth plane;
  ASSERT_TRUE(sim.render_plane(300.0, plane_rng, *frame, &plane).ok());
  const double image_dots = count(plane).visible;
  const double image_pixels = static_cast<double>(config.camera.width) * config.camera.height;
  for (std::uint64_t s = 0; s < 5; ++s) {
    const RenderMesh mesh = face_mesh(1'000'000 + s);
    ProtocolRng rng(s);
    SimTruth truth;
    ASSERT_TRUE(sim.render(mesh, rng, *frame, &truth).ok());
    const Counts c = count(truth);
    visible_out.push_back(c.visible);
    EXPECT_EQ(check(*frame, true), IrFrameCheck::kOk);
    for (const DotTruth& d : truth.dots) {
      if (!d.visible) continue;
      EXPECT_GT(d.point.z(), 200.0f);
      EXPECT_LT(d.point.z(), 420.0f);
      EXPECT_GT(d.signal_electrons, 0.0f);
    }
    const double face_pixels =
        static_cast<double>(render_dense_scan(mesh, PinholeCamera{config.camera.focal_px}).size());
    const double expected = image_dots * face_pixels / image_pixels;
    std::printf(
        "[ SimFace ] dot_count %u, identity %llu: %zu triangles, %d lit, %d visible dots (%.0f expected from "
        "the face's %.0f pixels)\n",
        config.projector.dot_count, static_cast<unsigned long long>(1'000'000 + s), mesh.triangles.size(), c.lit,
        c.visible, expected, face_pixels);
    EXPECT_NEAR(c.visible, expected, 0.1 * expected);
  }
}

TEST(SimFace, FrontalFaceAt300mmCollectsAbout1000Dots) {
  // The default module (about 7,500 dots over the image): a face covers about
  // 13.5% of the VGA image at 300 mm, so it shows about 1,000 dots. (The
  // render's speed: bench/capture_bench.cpp, BM_SimulateFrame.)
  SensorConfig config;  // noise on, as a frame would be
  std::vector<double> visible;
  expect_face_dot_count(config, visible);
  EXPECT_GE(median(visible), 800.0);
  EXPECT_LE(median(visible), 1400.0);
  // Half the dots, half the count: the dots on a face are its share of the image's.
  config.projector.dot_count /= 2;
  visible.clear();
  expect_face_dot_count(config, visible);
  EXPECT_GE(median(visible), 400.0);
  EXPECT_LE(median(visible), 700.0);
}

TEST(SimFace, IsolatedSpotCentroidsOnAFaceMatchTruth) {
  const SensorConfig config = fine_quantisation();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  auto frame = new_frame();
  // At 400 mm the brightest face spots still stay below 1023 DN at 0.5 e-/DN.
  ProtocolRng rng(1);
  SimTruth truth;
  ASSERT_TRUE(sim.render(face_mesh(1'000'003, 0.0, 100.0), rng, *frame, &truth).ok());
  const CentroidStats s = spot_centroids(config, *frame, truth);
  std::printf("[ SimFace ] %d isolated spots, centroid error mean %.4f px, max %.4f px\n", s.spots, s.mean_error,
              s.max_error);
  EXPECT_GT(s.spots, 30);
  EXPECT_LT(s.max_error, 0.05);
}

TEST(SimFace, TurnedFaceHidesLitDotsAndShowsUnlitShadow) {
  const SensorConfig config = noise_free();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  const Eigen::Vector3d projector(config.projector.baseline_mm, 0.0, 0.0);
  const CameraIntrinsics& cam = config.camera;
  auto frame = new_frame();
  int total_hidden = 0, total_blocked = 0;
  for (std::uint64_t s = 0; s < 5; ++s) {
    // Turned to the camera's right (negative yaw), the nose hides from the
    // camera a strip of cheek the projector, 25 mm further right, still lights.
    ProtocolRng rng(1);
    SimTruth truth;
    const RenderMesh mesh = face_mesh(1'000'000 + s, -45.0);
    ASSERT_TRUE(sim.render(mesh, rng, *frame, &truth).ok());
    const Counts c = count(truth);
    const RayCaster camera(mesh, Eigen::Vector3d::Zero());
    int hidden = 0, blocked = 0;
    for (const DotTruth& d : truth.dots) {
      if (!d.lit || d.visible) continue;
      ++hidden;
      const Eigen::Vector3d p = d.point.cast<double>();
      const auto first = camera.cast(p);
      if (first && first->distance < p.norm() - 0.5) ++blocked;
    }
    std::printf("[ SimFace ] yaw -45, identity %llu: %d lit, %d visible, %d lit but not visible (%d behind the face)\n",
                static_cast<unsigned long long>(1'000'000 + s), c.lit, c.visible, hidden, blocked);
    EXPECT_GT(c.lit, c.visible);
    total_hidden += hidden;
    total_blocked += blocked;
  }
  EXPECT_GE(total_hidden, 10);
  EXPECT_GE(total_blocked, total_hidden * 8 / 10);

  // Turned the other way, the nose throws a shadow the camera sees: face
  // pixels whose point the projector cannot reach. No dot lands there, so
  // away from every spot's footprint they hold ambient light only.
  ProtocolRng rng(1);
  SimTruth truth;
  const RenderMesh mesh = face_mesh(1'000'000, 45.0);
  ASSERT_TRUE(sim.render(mesh, rng, *frame, &truth).ok());
  const RayCaster camera(mesh, Eigen::Vector3d::Zero()), from_projector(mesh, projector);
  int shadow = 0, dark = 0;
  for (std::uint32_t y = 0; y < cam.height; ++y) {
    for (std::uint32_t x = 0; x < cam.width; ++x) {
      const auto hit = camera.cast(Eigen::Vector3d((x - cam.cx) / cam.focal_px, (y - cam.cy) / cam.focal_px, 1.0));
      if (!hit) continue;
      const Eigen::Vector3d to_point = hit->point - projector;
      const auto first = from_projector.cast(to_point);
      if (!first || first->distance >= to_point.norm() - 0.5) continue;
      ++shadow;
      bool near_spot = false;
      for (const DotTruth& d : truth.dots) {
        if (d.visible && std::abs(d.pixel.x() - static_cast<float>(x)) < 4.0f &&
            std::abs(d.pixel.y() - static_cast<float>(y)) < 4.0f) {
          near_spot = true;
        }
      }
      if (near_spot) continue;
      ++dark;
      EXPECT_NEAR(frame->at(x, y), ambient_dn(config, x), 0.5 + 1e-9);
    }
  }
  std::printf("[ SimFace ] yaw +45: %d face pixels in the projector's shadow, %d of them clear of every spot\n", shadow,
              dark);
  EXPECT_GT(shadow, 100);
  EXPECT_GT(dark, 20);
  for (const DotTruth& d : truth.dots) {
    if (!d.lit) continue;
    // A lit point is, by definition, the projector ray's first hit.
    const Eigen::Vector3d to_point = d.point.cast<double>() - projector;
    const auto first = from_projector.cast(to_point);
    ASSERT_TRUE(first);
    EXPECT_NEAR(first->distance, to_point.norm(), 1e-3);
  }
}

// ---------------------------------------------------------------- occlusion

TEST(SimOcclusion, OccluderCastsAShadowAndHidesLitDotsExactly) {
  // A wall at z = 400 behind a 40 x 40 x 4 mm box centred at z = 300. The
  // camera (origin) cannot see wall points whose ray crosses the box's front
  // face (z = 298); the projector (x = 25) lights no wall point whose ray
  // from it crosses the box.
  const SensorConfig config = noise_free();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  RenderMesh scene;
  add_quad(scene, Eigen::Vector3d(0.0, 0.0, 400.0), 800.0);
  add_mesh(scene, make_box(Eigen::Vector3f(0.f, 0.f, 300.f), Eigen::Vector3f(20.f, 20.f, 2.f),
                           Eigen::Matrix3f::Identity(), 4.0f));
  auto frame = new_frame();
  ProtocolRng rng(1);
  SimTruth truth;
  ASSERT_TRUE(sim.render(scene, rng, *frame, &truth).ok());
  const double b = config.projector.baseline_mm, s = 298.0 / 400.0;
  const auto camera_blocked = [&](const Eigen::Vector3d& p) {
    return std::abs(p.x() * s) < 20 && std::abs(p.y() * s) < 20;
  };
  const auto projector_blocked = [&](const Eigen::Vector3d& p) {
    return std::abs(b + (p.x() - b) * s) < 20 && std::abs(p.y() * s) < 20;
  };
  int on_wall = 0, hidden = 0, on_box = 0;
  for (const DotTruth& d : truth.dots) {
    if (!d.lit) continue;
    const Eigen::Vector3d p = d.point.cast<double>();
    if (std::abs(p.z() - 400.0) > 1e-3) {
      ++on_box;
      if (std::abs(p.z() - 298.0) < 1e-3) {
        EXPECT_TRUE(d.visible);  // the front face, seen by both
      } else {
        EXPECT_NEAR(p.x(), 20.0, 1e-3);  // the side turned to the projector, away from the camera
        EXPECT_FALSE(d.visible);
      }
      continue;
    }
    ++on_wall;
    EXPECT_FALSE(projector_blocked(p)) << p.transpose();
    const Eigen::Vector2d uv(config.camera.focal_px * p.x() / p.z() + config.camera.cx,
                             config.camera.focal_px * p.y() / p.z() + config.camera.cy);
    const bool inside =
        uv.x() >= -0.5 && uv.x() < config.camera.width - 0.5 && uv.y() >= -0.5 && uv.y() < config.camera.height - 0.5;
    EXPECT_EQ(d.visible, inside && !camera_blocked(p)) << p.transpose();
    if (inside && camera_blocked(p)) ++hidden;
  }
  std::printf("[ SimOcclusion ] %d dots on the box, %d on the wall, %d of them hidden from the camera\n", on_box,
              on_wall, hidden);
  EXPECT_GT(on_box, 10);
  EXPECT_GT(hidden, 5);

  // The shadow the camera sees: wall points it sees that the projector
  // cannot light, x in (-35.4, -26.8) mm at |y| < 26.8 mm. Away from the
  // lit wall on its left and the box on its right by more than a spot's
  // footprint (3.5 px = 2.5 mm), the pixels are ambient only.
  int shadow_pixels = 0;
  for (std::uint32_t y = 0; y < frame->height; ++y) {
    for (std::uint32_t x = 0; x < frame->width; ++x) {
      const double px = (x - config.camera.cx) / config.camera.focal_px * 400.0;
      const double py = (y - config.camera.cy) / config.camera.focal_px * 400.0;
      if (px < -32.6 || px > -29.6 || std::abs(py) > 18.0) continue;
      ++shadow_pixels;
      EXPECT_NEAR(frame->at(x, y), ambient_dn(config, x), 0.5 + 1e-9) << x << ", " << y;
    }
  }
  EXPECT_GT(shadow_pixels, 50);
}

// ---------------------------------------------------------------- photometry

double mean_central_signal(const SimTruth& truth, const DotPattern& pattern, double radius) {
  double sum = 0.0;
  int n = 0;
  for (const DotTruth& d : truth.dots) {
    if (d.visible && pattern.directions[d.dot].norm() < radius) {
      sum += double{d.signal_electrons};
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

TEST(SimPhotometry, SignalFallsWithTheSquareOfDistance) {
  const SensorConfig config = noise_free();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  auto frame = new_frame();
  ProtocolRng rng(1);
  SimTruth near, far;
  ASSERT_TRUE(sim.render_plane(300.0, rng, *frame, &near).ok());
  ASSERT_TRUE(sim.render_plane(500.0, rng, *frame, &far).ok());
  const double plane_ratio =
      mean_central_signal(far, sim.pattern(), 0.1) / mean_central_signal(near, sim.pattern(), 0.1);
  // A frontal target at 300 mm on the axis: the configured peak signal.
  EXPECT_NEAR(mean_central_signal(near, sim.pattern(), 0.1), config.photometry.peak_electrons_300mm, 0.03 * 6000.0);
  EXPECT_NEAR(plane_ratio, std::pow(0.6, 2), 0.02 * std::pow(0.6, 2));

  // The face moved from 300 to 500 mm: dots around the nose tip (within
  // 15 mm of the axis through it), whose depth goes from ~300 to ~500 mm.
  const auto nose_signal = [&](const SimTruth& truth) {
    double sum = 0.0;
    int n = 0;
    for (const DotTruth& d : truth.dots) {
      if (d.visible && std::hypot(d.point.x(), d.point.y()) < 15.0f) {
        sum += double{d.signal_electrons};
        ++n;
      }
    }
    EXPECT_GT(n, 5);
    return sum / std::max(n, 1);
  };
  SimTruth face_near, face_far;
  ASSERT_TRUE(sim.render(face_mesh(1'000'005), rng, *frame, &face_near).ok());
  ASSERT_TRUE(sim.render(face_mesh(1'000'005, 0.0, 200.0), rng, *frame, &face_far).ok());
  const double face_ratio = nose_signal(face_far) / nose_signal(face_near);
  std::printf("[ SimPhotometry ] mean spot signal 500 mm / 300 mm: plane %.4f, face (nose) %.4f, (300/500)^2 = %.4f\n",
              plane_ratio, face_ratio, std::pow(0.6, 2));
  EXPECT_NEAR(face_ratio, std::pow(0.6, 2), 0.1 * std::pow(0.6, 2));
}

TEST(SimPhotometry, SignalFollowsTheCosineTowardsTheCamera) {
  const SensorConfig config = noise_free();
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  const PhotometryConfig& ph = config.photometry;
  auto frame = new_frame();
  double previous = std::numeric_limits<double>::infinity();
  for (double yaw : {0.0, 30.0, 60.0, 75.0}) {
    RenderMesh scene;
    add_quad(scene, Eigen::Vector3d(0.0, 0.0, 400.0), 100.0, yaw);
    const Eigen::Vector3d normal =
        Eigen::AngleAxisd(yaw * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        Eigen::Vector3d(0, 0, -1);
    ProtocolRng rng(1);
    SimTruth truth;
    ASSERT_TRUE(sim.render(scene, rng, *frame, &truth).ok());
    double sum = 0.0;
    int n = 0;
    for (const DotTruth& d : truth.dots) {
      if (!d.visible) continue;
      const Eigen::Vector3d p = d.point.cast<double>();
      // The beam's power is the same at any distance and angle: only the way
      // back to the camera spreads, by the cosine towards the camera.
      const double cos_emission = normal.dot(-p.normalized());
      const double expected = ph.peak_electrons_300mm * ph.albedo * cos_emission * std::pow(300.0 / p.norm(), 2);
      EXPECT_NEAR(d.signal_electrons, expected, 1e-4 * expected);
      if ((p - Eigen::Vector3d(0, 0, 400)).norm() < 20.0) {
        sum += double{d.signal_electrons};
        ++n;
      }
    }
    ASSERT_GT(n, 3);
    const double mean = sum / n;
    std::printf("[ SimPhotometry ] plane turned %2.0f deg: mean central signal %.1f e-\n", yaw, mean);
    EXPECT_LT(mean, previous);
    previous = mean;
  }
}

TEST(SimPhotometry, AmbientAloneHasTheExpectedMeanGradientAndNoise) {
  for (double ambient : {150.0, 2000.0}) {
    SensorConfig config;
    config.photometry.ambient_electrons = ambient;
    const StructuredLightSimulator sim(config, make_dot_pattern(config));
    const PhotometryConfig& ph = config.photometry;
    auto frame = new_frame();
    ProtocolRng rng(11);
    SimTruth truth;
    ASSERT_TRUE(sim.render(RenderMesh{}, rng, *frame, &truth).ok());  // nothing in front: ambient light only
    EXPECT_EQ(count(truth).lit, 0);
    // Residuals against the expected mean of each column.
    double sum = 0.0, sum2 = 0.0;
    std::size_t n = 0;
    double left = 0.0, right = 0.0;
    for (std::uint32_t y = 0; y < frame->height; ++y) {
      for (std::uint32_t x = 0; x < frame->width; ++x) {
        const double r = frame->at(x, y) - ambient_dn(config, x);
        sum += r;
        sum2 += r * r;
        ++n;
        if (x < 10) left += frame->at(x, y);
        if (x >= frame->width - 10) right += frame->at(x, y);
      }
    }
    const double bias = sum / n, stddev = std::sqrt(sum2 / n - bias * bias);
    // Shot noise of the ambient mean (taken at mid-image) and read noise.
    const double mid = ambient * (1.0 - ph.ambient_gradient * 0.5);
    const double expected = std::sqrt(mid + ph.read_noise_electrons * ph.read_noise_electrons) / ph.electrons_per_dn;
    std::printf("[ SimPhotometry ] ambient %.0f e-: pixel std %.3f DN, expected %.3f DN, bias %.3f DN\n", ambient,
                stddev, expected, bias);
    EXPECT_NEAR(stddev, expected, 0.1 * expected);
    EXPECT_NEAR(bias, 0.0, 0.05);
    // The left-to-right falloff: right edge / left edge = 1 - gradient.
    const double w = frame->width;
    EXPECT_NEAR(right / left, (1.0 - ph.ambient_gradient * (w - 5.5) / w) / (1.0 - ph.ambient_gradient * 4.5 / w),
                0.005);
  }
}

// ---------------------------------------------------------------- output

TEST(SimOutput, EightAndTenBitFramesStayInRangeAndSaturate) {
  for (std::uint32_t bits : {8u, 10u}) {
    SensorConfig config;
    config.photometry.bits_per_pixel = bits;
    config.photometry.peak_electrons_300mm = 2e5;  // bright enough to saturate near spots
    const StructuredLightSimulator sim(config, make_dot_pattern(config));
    auto frame = new_frame();
    ProtocolRng rng(2);
    ASSERT_TRUE(sim.render_plane(250.0, rng, *frame, nullptr).ok());
    EXPECT_EQ(frame->bits_per_pixel, bits);
    EXPECT_EQ(check(*frame, true), IrFrameCheck::kOk);
    const std::uint16_t limit = static_cast<std::uint16_t>((1u << bits) - 1);
    const std::size_t n = std::size_t{frame->width} * frame->height;
    const std::uint16_t max = *std::max_element(frame->pixels, frame->pixels + n);
    EXPECT_EQ(max, limit);
  }
  // At 8 bits a DN is 4 of the 10-bit DNs.
  SensorConfig c10 = noise_free(), c8 = noise_free();
  c8.photometry.bits_per_pixel = 8;
  const StructuredLightSimulator s10(c10, make_dot_pattern(c10)), s8(c8, make_dot_pattern(c8));
  auto f10 = new_frame(), f8 = new_frame();
  ProtocolRng rng(1);
  ASSERT_TRUE(s10.render_plane(400.0, rng, *f10).ok());
  ASSERT_TRUE(s8.render_plane(400.0, rng, *f8).ok());
  for (std::size_t i = 0; i < std::size_t{f10->width} * f10->height; ++i) {
    ASSERT_NEAR(f8->pixels[i], f10->pixels[i] / 4.0, 0.5 + 0.125 + 1e-9) << i;
    ASSERT_LE(f8->pixels[i], 255);
  }
}

TEST(SimOutput, HeaderIsFilledAndTheSequenceIsLeftToTheCaller) {
  const SensorConfig config;
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  auto frame = new_frame();
  frame->sequence_number = 77;
  frame->capture_time_ns = 123;
  frame->valid = 0;
  ProtocolRng rng(1);
  ASSERT_TRUE(sim.render_plane(config.reference_distance_mm, rng, *frame).ok());
  EXPECT_EQ(frame->version, kIrFrameVersion);
  EXPECT_EQ(frame->width, 640u);
  EXPECT_EQ(frame->height, 480u);
  EXPECT_EQ(frame->bits_per_pixel, 10u);
  EXPECT_EQ(frame->valid, 1u);
  EXPECT_EQ(frame->sequence_number, 0u);
  EXPECT_EQ(frame->capture_time_ns, 0);
  EXPECT_EQ(check(*frame, true), IrFrameCheck::kOk);
}

TEST(SimOutput, SameSeedSameBytes) {
  const SensorConfig config;
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  const RenderMesh mesh = face_mesh(1'000'006, 15.0);
  auto a = new_frame(), b = new_frame(), c = new_frame();
  ProtocolRng ra(42), rb(42), rc(43);
  ASSERT_TRUE(sim.render(mesh, ra, *a).ok());
  ASSERT_TRUE(sim.render(mesh, rb, *b).ok());
  ASSERT_TRUE(sim.render(mesh, rc, *c).ok());
  const std::size_t bytes = sizeof(std::uint16_t) * a->width * a->height;
  EXPECT_EQ(std::memcmp(a->pixels, b->pixels, bytes), 0);
  EXPECT_NE(std::memcmp(a->pixels, c->pixels, bytes), 0);
  EXPECT_EQ(ra.next(), rb.next());  // both generators advanced alike
  // Noise off: the generator is not touched.
  const SensorConfig quiet = noise_free();
  const StructuredLightSimulator silent(quiet, make_dot_pattern(quiet));
  ProtocolRng r1(9), r2(9);
  ASSERT_TRUE(silent.render(mesh, r1, *a).ok());
  EXPECT_EQ(r1.next(), r2.next());
}

TEST(SimOutput, RejectsBadConfigurationsAndScenes) {
  auto frame = new_frame();
  ProtocolRng rng(1);
  SensorConfig bad_bits;
  bad_bits.photometry.bits_per_pixel = 12;
  const StructuredLightSimulator s1(bad_bits, make_dot_pattern(bad_bits));
  frame->valid = 1;
  EXPECT_FALSE(s1.render_plane(400.0, rng, *frame).ok());
  EXPECT_EQ(frame->valid, 0u);

  SensorConfig too_big;
  too_big.camera.width = kIrFrameMaxWidth + 1;
  const StructuredLightSimulator s2(too_big, DotPattern{});
  EXPECT_FALSE(s2.render(RenderMesh{}, rng, *frame).ok());

  const SensorConfig config;
  const StructuredLightSimulator sim(config, make_dot_pattern(config));
  EXPECT_FALSE(sim.render_plane(0.0, rng, *frame).ok());
  EXPECT_FALSE(sim.render_plane(std::nan(""), rng, *frame).ok());
  RenderMesh broken;
  broken.vertices = {{0.f, 0.f, 300.f}};
  broken.triangles = {{0, 1, 2}};
  broken.surface = {Surface::kFace};
  const Status s = sim.render(broken, rng, *frame);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(frame->valid, 0u);
}

}  // namespace
}  // namespace sparseface
