// The speckle decoder (capture/decode/) against ground truth from a small
// test-only renderer: pixel-integrated Gaussian spots (erf) for the dot
// pattern's rays cast from the projector onto analytic surfaces (planes,
// spheres), with the simulator's photometry (capture/sim/ documents it) and
// Gaussian shot + read noise. It does not use the simulator itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "capture/decode/dot_detector.h"
#include "capture/decode/reference_pattern.h"
#include "capture/decode/speckle_decoder.h"
#include "capture/dot_pattern.h"

// decode() makes no heap allocation: tests/common/allocation_counter.h counts them.
#include "tests/common/allocation_counter.h"

namespace sparseface {
namespace {

using Vec3 = Eigen::Vector3d;

// ---------------------------------------------------------------- renderer

struct Surface {
  enum Kind { kPlane, kSphere } kind = kPlane;
  Vec3 a = Vec3::Zero();  // plane: unit normal; sphere: centre
  double b = 0.0;         // plane: n . P = b; sphere: radius
  double albedo = 0.8;
};

Surface plane(const Vec3& normal, const Vec3& through, double albedo = 0.8) {
  const Vec3 n = normal.normalized();
  return {Surface::kPlane, n, n.dot(through), albedo};
}
Surface sphere(const Vec3& centre, double radius, double albedo = 0.8) {
  return {Surface::kSphere, centre, radius, albedo};
}

// Nearest t > 0 with origin + t dir on the surface.
std::optional<double> intersect(const Surface& s, const Vec3& origin, const Vec3& dir) {
  if (s.kind == Surface::kPlane) {
    const double den = s.a.dot(dir);
    if (std::abs(den) < 1e-12) return std::nullopt;
    const double t = (s.b - s.a.dot(origin)) / den;
    return t > 1e-9 ? std::optional<double>(t) : std::nullopt;
  }
  const Vec3 oc = origin - s.a;
  const double qa = dir.squaredNorm(), qb = 2.0 * oc.dot(dir), qc = oc.squaredNorm() - s.b * s.b;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) return std::nullopt;
  const double r = std::sqrt(disc);
  const double t0 = (-qb - r) / (2.0 * qa), t1 = (-qb + r) / (2.0 * qa);
  if (t0 > 1e-9) return t0;
  if (t1 > 1e-9) return t1;
  return std::nullopt;
}

Vec3 normal_at(const Surface& s, const Vec3& p) { return s.kind == Surface::kPlane ? s.a : (p - s.a) / s.b; }

struct Hit {
  double t = 0.0;
  int surface = -1;
};
Hit nearest(const std::vector<Surface>& scene, const Vec3& origin, const Vec3& dir) {
  Hit h;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (auto t = intersect(scene[i], origin, dir); t && (h.surface < 0 || *t < h.t)) h = {*t, static_cast<int>(i)};
  }
  return h;
}

struct TruthDot {
  bool visible = false;
  double u = 0, v = 0;  // image position
  double z = 0;         // true depth, mm
  double u_ref = 0;     // where the dot is in the reference image (frontal plane at Z0)
  double signal = 0;    // electrons
};

struct RenderOptions {
  bool noise = true;
  std::uint32_t hot_pixels = 0;
  double drop_fraction = 0.0;  // dots removed (a DoE defect, a dirty window)
  // The scene's light instead of the config's (laser power, ambient IR,
  // albedo): the decoder keeps the module it was calibrated for.
  std::optional<PhotometryConfig> photometry = std::nullopt;
};

// Renders `scene` as the module sees it; truth has one entry per pattern dot.
void render(const SensorConfig& cfg, const DotPattern& pattern, const std::vector<Surface>& scene, std::uint64_t seed,
            IrFrame& out, std::vector<TruthDot>& truth, const RenderOptions& opt = {}) {
  const CameraIntrinsics& cam = cfg.camera;
  const PhotometryConfig& ph = opt.photometry ? *opt.photometry : cfg.photometry;
  const int w = static_cast<int>(cam.width), h = static_cast<int>(cam.height);
  const double f = cam.focal_px, B = cfg.projector.baseline_mm;
  const Vec3 L(B, 0.0, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);

  std::vector<double> signal(static_cast<std::size_t>(w) * h, 0.0);
  truth.assign(pattern.directions.size(), {});
  const double erf_scale = 1.0 / (ph.spot_sigma_px * std::sqrt(2.0));
  for (std::size_t k = 0; k < pattern.directions.size(); ++k) {
    const Eigen::Vector2d& d = pattern.directions[k];
    TruthDot& td = truth[k];
    td.u_ref = f * d.x() + cam.cx + f * B / cfg.reference_distance_mm;
    const Vec3 dir(d.x(), d.y(), 1.0);
    const Hit hit = nearest(scene, L, dir);
    if (hit.surface < 0) continue;
    const Vec3 p = L + hit.t * dir;
    if (p.z() <= 1.0) continue;
    const double u = f * p.x() / p.z() + cam.cx, v = f * p.y() / p.z() + cam.cy;
    if (u < -0.5 || u >= w - 0.5 || v < -0.5 || v >= h - 0.5) continue;
    const Surface& s = scene[static_cast<std::size_t>(hit.surface)];
    Vec3 n = normal_at(s, p);
    const Vec3 to_l = L - p, to_c = -p;
    if (s.kind == Surface::kPlane && n.dot(to_c) < 0.0) n = -n;
    if (n.dot(to_c) <= 0.0 || n.dot(to_l) <= 0.0) continue;
    const Hit cam_hit = nearest(scene, Vec3::Zero(), p.normalized());
    if (cam_hit.surface >= 0 && cam_hit.t < p.norm() - 0.5) continue;
    if (opt.drop_fraction > 0.0 && uni(rng) < opt.drop_fraction) continue;
    // A dot is a beam of fixed power: only the way back to the camera spreads
    // (1 / d^2), and the surface sends it back by the cosine towards the camera.
    const double cos_emission = n.dot(to_c) / to_c.norm();
    const double sig = ph.peak_electrons_300mm * s.albedo * cos_emission * std::pow(300.0 / p.norm(), 2);
    td = {true, u, v, p.z(), td.u_ref, sig};
    const int i0 = static_cast<int>(std::lround(u)), j0 = static_cast<int>(std::lround(v));
    double ex[8], ey[8];
    for (int m = 0; m < 8; ++m) {
      ex[m] = 0.5 * std::erf((i0 - 3 - 0.5 + m - u) * erf_scale);
      ey[m] = 0.5 * std::erf((j0 - 3 - 0.5 + m - v) * erf_scale);
    }
    for (int b = 0; b < 7; ++b) {
      const int y = j0 - 3 + b;
      if (y < 0 || y >= h) continue;
      for (int a = 0; a < 7; ++a) {
        const int x = i0 - 3 + a;
        if (x < 0 || x >= w) continue;
        signal[static_cast<std::size_t>(y) * w + x] += sig * (ey[b + 1] - ey[b]) * (ex[a + 1] - ex[a]);
      }
    }
  }
  const double dn_per_e = 1.0 / (ph.electrons_per_dn * (ph.bits_per_pixel == 8 ? 4.0 : 1.0));
  const double max_dn = static_cast<double>((1u << ph.bits_per_pixel) - 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double mean =
          ph.ambient_electrons * (1.0 - ph.ambient_gradient * x / w) + signal[static_cast<std::size_t>(y) * w + x];
      double e = mean;
      if (opt.noise) e = std::max(0.0, mean + std::sqrt(mean) * normal(rng)) + ph.read_noise_electrons * normal(rng);
      out.pixels[static_cast<std::size_t>(y) * w + x] =
          static_cast<std::uint16_t>(std::clamp(std::nearbyint(e * dn_per_e), 0.0, max_dn));
    }
  }
  for (std::uint32_t i = 0; i < opt.hot_pixels; ++i) {
    const auto x = static_cast<std::size_t>(uni(rng) * w), y = static_cast<std::size_t>(uni(rng) * h);
    out.pixels[y * w + x] = static_cast<std::uint16_t>(std::min(max_dn, 100.0 + uni(rng) * (max_dn - 100.0)));
  }
  set_ir_frame_header(out, cam.width, cam.height, ph.bits_per_pixel);
  out.valid = 1;
}

// ---------------------------------------------------------------- evaluation

struct Evaluation {
  std::size_t visible = 0;    // truth dots in the image (2.5 px margin), at most 500 mm away
  std::size_t decodable = 0;  // ... whose reference position is in the reference image too
  std::size_t decoded = 0;    // points
  std::size_t correct = 0;    // decodable dots with a point within 5 mm
  std::size_t outliers = 0;   // points > 5 mm off, or at no dot
  double median_error = 0.0;  // |Z - Z_true| over the points that are at a dot at most 575 mm away, mm
  double p90_error = 0.0;
  std::size_t far_points = 0;  // points at a dot beyond 575 mm (a far wall): in the outliers, not in the errors
  double far_median_error = 0.0;
  double max_inlier_error = 0.0;
  // (confidence, |Z - Z_true|) of each point at a dot at most 575 mm away.
  std::vector<std::pair<int, double>> confidence_error;
  double decoded_fraction() const { return decodable ? static_cast<double>(correct) / decodable : 0.0; }
  double outlier_fraction() const { return decoded ? static_cast<double>(outliers) / decoded : 0.0; }
};

Evaluation evaluate(const SensorConfig& cfg, const std::vector<TruthDot>& truth, const SparseFrame& frame) {
  const CameraIntrinsics& cam = cfg.camera;
  const double margin = 2.5;  // the detector needs a 5 x 5 window
  const auto inside = [&](double u, double v) {
    return u >= margin && u <= cam.width - 1 - margin && v >= margin && v <= cam.height - 1 - margin;
  };
  Evaluation e;
  std::vector<std::vector<std::size_t>> rows(cam.height);
  std::vector<bool> decodable(truth.size(), false), hit(truth.size(), false);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const TruthDot& t = truth[k];
    if (!t.visible) continue;
    rows[static_cast<std::size_t>(std::clamp(t.v, 0.0, cam.height - 1.0))].push_back(k);
    // The targets are for 250-500 mm: dots beyond 500 mm (a far wall) are not counted as missed.
    if (!inside(t.u, t.v) || t.z > 500.0) continue;
    ++e.visible;
    if (inside(t.u_ref, t.v)) {
      decodable[k] = true;
      ++e.decodable;
    }
  }
  std::vector<double> errors, far_errors;
  for (std::uint32_t i = 0; i < frame.count; ++i) {
    const double x = frame.xyz[i][0], y = frame.xyz[i][1], z = frame.xyz[i][2];
    const double u = cam.focal_px * x / z + cam.cx, v = cam.focal_px * y / z + cam.cy;
    double best = 1.0;
    std::size_t best_k = truth.size();
    for (int r = static_cast<int>(v) - 2; r <= static_cast<int>(v) + 2; ++r) {
      if (r < 0 || r >= static_cast<int>(cam.height)) continue;
      for (std::size_t k : rows[static_cast<std::size_t>(r)]) {
        const double d = std::hypot(truth[k].u - u, truth[k].v - v);
        if (d < best) best = d, best_k = k;
      }
    }
    ++e.decoded;
    if (best_k == truth.size()) {
      ++e.outliers;
      continue;
    }
    const double err = std::abs(z - truth[best_k].z);
    if (truth[best_k].z > 575.0) {  // well beyond the 500 mm planes, short of the 650 mm walls
      ++e.far_points;
      far_errors.push_back(err);
    } else {
      errors.push_back(err);
      e.confidence_error.emplace_back(int{frame.confidence[i]}, err);
    }
    if (err > 5.0) {
      ++e.outliers;
    } else {
      e.max_inlier_error = std::max(e.max_inlier_error, err);
      if (decodable[best_k] && !hit[best_k]) {
        hit[best_k] = true;
        ++e.correct;
      }
    }
  }
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    e.median_error = errors[errors.size() / 2];
    e.p90_error = errors[errors.size() * 9 / 10];
  }
  if (!far_errors.empty()) {
    std::sort(far_errors.begin(), far_errors.end());
    e.far_median_error = far_errors[far_errors.size() / 2];
  }
  return e;
}

void print(const char* what, const Evaluation& e, const DecodeStats& s) {
  std::printf(
      "[ decode   ] %s: visible %zu, decodable %zu, points %zu, decoded %.2f%% of decodable (%.2f%% of visible), "
      "median |dZ| %.3f mm, p90 %.3f mm, max inlier %.2f mm, outliers %zu (%.3f%%); beyond 575 mm %zu points, "
      "median |dZ| %.3f mm; stats: detected %u decoded %u ambiguous %u out_of_range %u inconsistent %u\n",
      what, e.visible, e.decodable, e.decoded, 100.0 * e.decoded_fraction(),
      e.visible ? 100.0 * static_cast<double>(e.correct) / static_cast<double>(e.visible) : 0.0, e.median_error,
      e.p90_error, e.max_inlier_error, e.outliers, 100.0 * e.outlier_fraction(), e.far_points, e.far_median_error,
      s.detected, s.decoded, s.ambiguous, s.out_of_range, s.inconsistent);
}

// ---------------------------------------------------------------- fixtures

// The module at half the shipped dot density (3,600 instead of 7,500 dots
// over the view): these tests fill the whole view with planes, and at the
// shipped density a frontal plane has more dots than a SparseFrame holds
// (4,096). Faces at the shipped density are measured by `sparseface eval sensor`.
const SensorConfig& config() {
  static const SensorConfig cfg = [] {
    SensorConfig c;
    c.projector.dot_count = 3600;
    return c;
  }();
  return cfg;
}
const DotPattern& pattern() {
  static const DotPattern p = make_dot_pattern(config());
  return p;
}

std::vector<Surface> frontal(double z, double albedo = 0.8) { return {plane(Vec3(0, 0, -1), Vec3(0, 0, z), albedo)}; }

// Calibration from four noisy frames of the frontal plane at Z0 (albedo 1, as the simulator's target).
const ReferencePattern& reference() {
  static const ReferencePattern ref = [] {
    std::vector<IrFrame> frames(4);
    std::vector<TruthDot> truth;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      render(config(), pattern(), frontal(config().reference_distance_mm, 1.0), 1000 + i, frames[i], truth);
    }
    auto r = calibrate_reference(frames, config());
    if (!r.ok()) {
      ADD_FAILURE() << r.error().message;
      return ReferencePattern{config(), {}};
    }
    return std::move(r).value();
  }();
  return ref;
}

SpeckleDecoder& decoder() {
  static SpeckleDecoder dec(reference());
  return dec;
}

struct Decoded {
  Evaluation eval;
  DecodeStats stats;
  std::size_t saturated_pixels = 0;  // at the top code of the frame's bit depth
};
Decoded decode_scene(const std::vector<Surface>& scene, std::uint64_t seed, const RenderOptions& opt = {},
                     const char* name = nullptr) {
  auto frame = std::make_unique<IrFrame>();
  auto out = std::make_unique<SparseFrame>();
  std::vector<TruthDot> truth;
  render(config(), pattern(), scene, seed, *frame, truth, opt);
  frame->sequence_number = seed;
  Decoded d;
  const std::uint16_t top = static_cast<std::uint16_t>((1u << frame->bits_per_pixel) - 1);
  for (std::size_t i = 0; i < std::size_t{frame->width} * frame->height; ++i)
    d.saturated_pixels += frame->pixels[i] == top;
  const Status s = decoder().decode(*frame, *out, &d.stats);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  EXPECT_EQ(check(*out), FrameCheck::kOk);
  EXPECT_EQ(out->sequence_number, seed);
  // Every detection has one outcome, and the outcomes add up to the stats.
  std::size_t outcome_count[5] = {};
  for (DotOutcome o : decoder().last_outcomes()) ++outcome_count[static_cast<int>(o)];
  EXPECT_EQ(decoder().last_outcomes().size(), d.stats.detected);
  EXPECT_EQ(outcome_count[static_cast<int>(DotOutcome::kDecoded)], out->count);
  EXPECT_EQ(outcome_count[static_cast<int>(DotOutcome::kAmbiguous)], d.stats.ambiguous);
  EXPECT_EQ(outcome_count[static_cast<int>(DotOutcome::kOutOfRange)], d.stats.out_of_range);
  EXPECT_EQ(outcome_count[static_cast<int>(DotOutcome::kInconsistent)] +
                outcome_count[static_cast<int>(DotOutcome::kUncertain)],
            d.stats.inconsistent);
  // The scratch is reset between frames: the same frame again gives the same bytes.
  auto again = std::make_unique<SparseFrame>();
  EXPECT_TRUE(decoder().decode(*frame, *again).ok());
  EXPECT_EQ(again->count, out->count);
  EXPECT_EQ(std::memcmp(again->xyz, out->xyz, sizeof(out->xyz[0]) * out->count), 0);
  EXPECT_EQ(std::memcmp(again->confidence, out->confidence, out->count), 0);
  d.eval = evaluate(config(), truth, *out);
  if (name != nullptr) print(name, d.eval, d.stats);
  return d;
}

// ---------------------------------------------------------------- detector

TEST(DecodeDetector, FindsIsolatedNoiseFreeSpotsWithSubpixelCentres) {
  SensorConfig cfg = config();
  cfg.photometry.noise = false;
  auto frame = std::make_unique<IrFrame>();
  // A 12 px grid of spots at random sub-pixel offsets on a frontal "plane" (direct rendering).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> off(-0.5, 0.5), amp(1500.0, 8000.0);
  const int w = static_cast<int>(cfg.camera.width), h = static_cast<int>(cfg.camera.height);
  std::vector<double> img(static_cast<std::size_t>(w) * h, 0.0);
  std::vector<Eigen::Vector2d> spots;
  const double s = 1.0 / (cfg.photometry.spot_sigma_px * std::sqrt(2.0));
  for (int gy = 8; gy < h - 8; gy += 12) {
    for (int gx = 8; gx < w - 8; gx += 12) {
      const double u = gx + off(rng), v = gy + off(rng), e = amp(rng);
      spots.emplace_back(u, v);
      for (int y = gy - 4; y <= gy + 4; ++y) {
        for (int x = gx - 4; x <= gx + 4; ++x) {
          const double fx = 0.5 * (std::erf((x + 0.5 - u) * s) - std::erf((x - 0.5 - u) * s));
          const double fy = 0.5 * (std::erf((y + 0.5 - v) * s) - std::erf((y - 0.5 - v) * s));
          img[static_cast<std::size_t>(y) * w + x] += e * fx * fy;
        }
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double e = cfg.photometry.ambient_electrons * (1.0 - cfg.photometry.ambient_gradient * x / w) +
                       img[static_cast<std::size_t>(y) * w + x];
      frame->pixels[static_cast<std::size_t>(y) * w + x] =
          static_cast<std::uint16_t>(std::nearbyint(e / cfg.photometry.electrons_per_dn));
    }
  }
  frame->width = cfg.camera.width;
  frame->height = cfg.camera.height;
  frame->valid = 1;

  DotDetector detector(cfg);
  std::vector<DetectedDot> dots(8192);
  const std::size_t n = detector.detect(*frame, dots);
  std::size_t found = 0;
  double worst = 0.0;
  for (const Eigen::Vector2d& p : spots) {
    double best = 1.0;
    for (std::size_t i = 0; i < n; ++i)
      best = std::min(best, std::hypot(double{dots[i].u} - p.x(), double{dots[i].v} - p.y()));
    if (best < 0.5) {
      ++found;
      worst = std::max(worst, best);
    }
  }
  std::printf("[ decode   ] noise-free spots: %zu of %zu found, %zu detections, worst centroid error %.4f px\n", found,
              spots.size(), n, worst);
  EXPECT_GE(found, spots.size() * 99 / 100);
  EXPECT_EQ(n, found);
  EXPECT_LT(worst, 0.05);
}

// The pixel passes work on 64-pixel chunks, 16 lanes at a time, with a
// separate path for a partial last chunk, and read one pixel beyond a row at
// the frame's left and right edges: frames whose width is a multiple of 64,
// one that is not and an odd one, each with spots on the outermost columns
// and rows the 5 x 5 window allows (centres 2 px from the edge).
class DecodeDetectorSizes : public ::testing::TestWithParam<std::pair<std::uint32_t, std::uint32_t>> {};

TEST_P(DecodeDetectorSizes, FindsEverySpotUpToTheMargins) {
  SensorConfig cfg = config();
  cfg.photometry.noise = false;
  const auto [width, height] = GetParam();
  const int w = static_cast<int>(width), h = static_cast<int>(height);
  std::mt19937_64 rng(width * 1000 + height);
  std::uniform_real_distribution<double> off(-0.3, 0.3), amp(1500.0, 8000.0);
  std::vector<int> xs{2, 3}, ys{2, 3};  // the margin: the window's first columns and rows
  for (int x = 9; x < w - 9; x += 11) xs.push_back(x);
  xs.insert(xs.end(), {w - 4, w - 3});
  for (int y = 9; y < h - 9; y += 11) ys.push_back(y);
  ys.insert(ys.end(), {h - 4, h - 3});
  std::vector<double> img(static_cast<std::size_t>(w) * h, 0.0);
  std::vector<Eigen::Vector2d> spots;
  const double s = 1.0 / (cfg.photometry.spot_sigma_px * std::sqrt(2.0));
  for (std::size_t iy = 0; iy < ys.size(); ++iy) {
    for (std::size_t ix = 0; ix < xs.size(); ++ix) {
      // Spots a pixel apart would merge: on the two margin columns and rows,
      // every other one.
      const bool edge_x = ix < 2 || ix + 2 >= xs.size(), edge_y = iy < 2 || iy + 2 >= ys.size();
      if ((edge_x && (ix + iy) % 2 != 0) || (edge_y && !edge_x && (ix + iy) % 2 != 0)) continue;
      if (edge_x && edge_y && (ix % 2 != 0 || iy % 2 != 0)) continue;
      const int gx = xs[ix], gy = ys[iy];
      // The centre stays on the margin's side of its pixel: its peak pixel is gx or gx + 1 only inward.
      const double ox = gx <= 3 ? std::abs(off(rng)) : gx >= w - 4 ? -std::abs(off(rng)) : off(rng);
      const double oy = gy <= 3 ? std::abs(off(rng)) : gy >= h - 4 ? -std::abs(off(rng)) : off(rng);
      const double u = gx + ox, v = gy + oy, e = amp(rng);
      spots.emplace_back(u, v);
      for (int y = std::max(gy - 4, 0); y <= std::min(gy + 4, h - 1); ++y) {
        for (int x = std::max(gx - 4, 0); x <= std::min(gx + 4, w - 1); ++x) {
          const double fx = 0.5 * (std::erf((x + 0.5 - u) * s) - std::erf((x - 0.5 - u) * s));
          const double fy = 0.5 * (std::erf((y + 0.5 - v) * s) - std::erf((y - 0.5 - v) * s));
          img[static_cast<std::size_t>(y) * w + x] += e * fx * fy;
        }
      }
    }
  }
  auto frame = std::make_unique<IrFrame>();
  for (std::size_t i = 0; i < img.size(); ++i) {
    frame->pixels[i] = static_cast<std::uint16_t>(
        std::nearbyint((cfg.photometry.ambient_electrons + img[i]) / cfg.photometry.electrons_per_dn));
  }
  frame->width = width;
  frame->height = height;
  frame->valid = 1;

  DotDetector detector(cfg);
  std::vector<DetectedDot> dots(16384);
  const std::size_t n = detector.detect(*frame, dots);
  std::size_t found = 0, found_edge = 0, edge = 0;
  double worst = 0.0;
  for (const Eigen::Vector2d& p : spots) {
    const bool on_edge = p.x() < 4.0 || p.y() < 4.0 || p.x() > w - 5.0 || p.y() > h - 5.0;
    edge += on_edge ? 1 : 0;
    double best = 1.0;
    for (std::size_t i = 0; i < n; ++i)
      best = std::min(best, std::hypot(double{dots[i].u} - p.x(), double{dots[i].v} - p.y()));
    if (best < 0.5) {
      ++found;
      found_edge += on_edge ? 1 : 0;
      worst = std::max(worst, best);
    }
  }
  std::printf(
      "[ decode   ] %u x %u: %zu of %zu spots found (%zu of %zu at the margins), %zu detections, worst %.4f px\n",
      width, height, found, spots.size(), found_edge, edge, n, worst);
  EXPECT_EQ(found, spots.size());
  EXPECT_EQ(n, found);
  EXPECT_LT(worst, 0.05);
  ASSERT_GT(edge, 8u);
}

INSTANTIATE_TEST_SUITE_P(Widths, DecodeDetectorSizes,
                         ::testing::Values(std::pair<std::uint32_t, std::uint32_t>{640, 480},
                                           std::pair<std::uint32_t, std::uint32_t>{600, 301},
                                           std::pair<std::uint32_t, std::uint32_t>{333, 97},
                                           std::pair<std::uint32_t, std::uint32_t>{64, 16}));

TEST(DecodeDetector, IgnoresHotPixelsAndFlatBackground) {
  SensorConfig cfg = config();
  auto frame = std::make_unique<IrFrame>();
  std::vector<TruthDot> truth;
  // No surface: ambient and noise only, plus hot pixels.
  render(cfg, pattern(), {}, 11, *frame, truth, {.noise = true, .hot_pixels = 200});
  // At 5 sigma the detector alone finds nothing (the hot pixels fail the width gate) ...
  DotDetectorOptions strict;
  strict.threshold_sigma = 5.0f;
  DotDetector detector(cfg, strict);
  std::vector<DetectedDot> dots(8192);
  const std::size_t n = detector.detect(*frame, dots);
  std::printf("[ decode   ] empty frame with 200 hot pixels: %zu detections at 5 sigma (%u candidates, %u rejected)\n",
              n, detector.last_counters().candidates, detector.last_counters().rejected_shape);
  EXPECT_LE(n, 2u);
  // ... and at the default 3.5 sigma the noise peaks it keeps decode to nothing.
  SpeckleDecoder dec(reference());
  auto out = std::make_unique<SparseFrame>();
  DecodeStats stats;
  ASSERT_TRUE(dec.decode(*frame, *out, &stats).ok());
  std::printf("[ decode   ] empty frame, default threshold: %u detections, %u points\n", stats.detected, out->count);
  EXPECT_LE(out->count, 2u);
  frame->valid = 0;
  EXPECT_EQ(detector.detect(*frame, dots), 0u);
}

// ---------------------------------------------------------------- calibration

TEST(DecodeReference, CalibrationMatchesTruthFromFourNoisyFrames) {
  const ReferencePattern& ref = reference();
  ASSERT_FALSE(ref.dots.empty());
  std::vector<TruthDot> truth;
  auto frame = std::make_unique<IrFrame>();
  render(config(), pattern(), frontal(config().reference_distance_mm, 1.0), 1000, *frame, truth);
  std::vector<double> errors;
  double sum_sq = 0.0;
  std::size_t expected = 0;
  for (const TruthDot& t : truth) {
    if (!t.visible || t.u < 2.5 || t.u > config().camera.width - 3.5 || t.v < 2.5 ||
        t.v > config().camera.height - 3.5) {
      continue;
    }
    ++expected;
    double best = 0.5;
    Eigen::Vector2d e(0, 0);
    for (const Eigen::Vector2f& d : ref.dots) {
      const double dist = std::hypot(double{d.x()} - t.u, double{d.y()} - t.v);
      if (dist < best) best = dist, e = Eigen::Vector2d(double{d.x()} - t.u, double{d.y()} - t.v);
    }
    if (best < 0.5) {
      errors.push_back(best);
      sum_sq += e.squaredNorm();
    }
  }
  // Spurious: reference dots at no visible dot (the border included).
  std::size_t spurious = 0;
  for (const Eigen::Vector2f& d : ref.dots) {
    bool near = false;
    for (const TruthDot& t : truth)
      near = near || (t.visible && std::hypot(double{d.x()} - t.u, double{d.y()} - t.v) < 0.5);
    spurious += near ? 0 : 1;
  }
  ASSERT_FALSE(errors.empty());
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2], p99 = errors[errors.size() * 99 / 100];
  const double rms_axis = std::sqrt(sum_sq / (2.0 * static_cast<double>(errors.size())));
  std::printf(
      "[ decode   ] reference: %zu dots (%zu spurious), %zu of %zu expected matched, error per axis rms %.4f px; "
      "radial median %.4f p99 %.4f max %.4f px\n",
      ref.dots.size(), spurious, errors.size(), expected, rms_axis, median, p99, errors.back());
  EXPECT_GE(errors.size(), expected * 995 / 1000);
  EXPECT_LE(spurious, 2u);
  // Four frames of a 400 mm plane give ~1,900 electrons a dot over ~180 e^2
  // of background variance a pixel: the centroid's own noise is ~0.06 px a
  // frame, ~0.03 px for the mean of four, so 0.03 px is the per-axis rms.
  EXPECT_LT(rms_axis, 0.035);
  EXPECT_LT(median, 0.045);
}

TEST(DecodeReference, RejectsBadInput) {
  std::vector<IrFrame> none;
  EXPECT_FALSE(calibrate_reference(none, config()).ok());
  std::vector<IrFrame> frames(1);
  std::vector<TruthDot> truth;
  render(config(), pattern(), frontal(400.0, 1.0), 5, frames[0], truth);
  frames[0].valid = 0;
  EXPECT_FALSE(calibrate_reference(frames, config()).ok());
  frames[0].valid = 1;
  frames[0].width = 320;
  EXPECT_FALSE(calibrate_reference(frames, config()).ok());
  frames[0].width = config().camera.width;
  std::fill(frames[0].pixels, frames[0].pixels + 640 * 480, std::uint16_t{40});
  EXPECT_FALSE(calibrate_reference(frames, config()).ok());  // no dots
}

// ---------------------------------------------------------------- decoding

TEST(DecodeSpeckle, FrontalPlaneAt300mm) {
  const Decoded d = decode_scene(frontal(300.0), 21, {}, "plane 300 mm");
  EXPECT_LT(d.eval.median_error, 0.3);
  EXPECT_GE(d.eval.decoded_fraction(), 0.97);
  EXPECT_EQ(d.eval.outliers, 0u);
  EXPECT_EQ(d.stats.decoded + d.stats.ambiguous + d.stats.out_of_range + d.stats.inconsistent, d.stats.detected);
}

TEST(DecodeSpeckle, FrontalPlanesAcrossTheRange) {
  for (double z : {250.0, 400.0, 500.0}) {
    char name[64];
    std::snprintf(name, sizeof name, "plane %.0f mm", z);
    const Decoded d = decode_scene(frontal(z), 30 + static_cast<std::uint64_t>(z), {}, name);
    // At 500 mm a dot is ~2,200 electrons (a plane of albedo 1, SNR ~25, depth sigma ~0.8 mm).
    EXPECT_GE(d.eval.decoded_fraction(), 0.95) << z;
    EXPECT_LE(d.eval.outlier_fraction(), 0.005) << z;
    if (z <= 400.0) {
      EXPECT_LT(d.eval.median_error, 0.5) << z;
    }
  }
}

TEST(DecodeSpeckle, EightBitFrames) {
  // The same module at 8 bits (4x the electrons per DN): a dot at 300 mm peaks at ~75 DN over ~0.9 DN of noise.
  SensorConfig cfg8 = config();
  cfg8.photometry.bits_per_pixel = 8;
  SpeckleDecoder dec(ReferencePattern{cfg8, reference().dots});
  auto frame = std::make_unique<IrFrame>();
  auto out = std::make_unique<SparseFrame>();
  std::vector<TruthDot> truth;
  render(cfg8, pattern(), frontal(300.0), 31, *frame, truth);
  DecodeStats stats;
  ASSERT_TRUE(dec.decode(*frame, *out, &stats).ok());
  const Evaluation e = evaluate(cfg8, truth, *out);
  print("plane 300 mm, 8 bits", e, stats);
  EXPECT_LT(e.median_error, 0.3);
  EXPECT_GE(e.decoded_fraction(), 0.95);
  EXPECT_LE(e.outlier_fraction(), 0.005);
}

TEST(DecodeSpeckle, TiltedPlane40Degrees) {
  const double a = 40.0 * std::acos(-1.0) / 180.0;
  const Decoded d =
      decode_scene({plane(Vec3(std::sin(a), 0.0, -std::cos(a)), Vec3(0, 0, 350.0))}, 22, {}, "plane tilted 40 deg");
  EXPECT_LT(d.eval.median_error, 0.5);
  EXPECT_LE(d.eval.outlier_fraction(), 0.005);
  EXPECT_GE(d.eval.decoded_fraction(), 0.95);
}

TEST(DecodeSpeckle, SphereBeforeAWall) {
  const std::vector<Surface> scene = {sphere(Vec3(0, 0, 380.0), 80.0), frontal(650.0)[0]};
  const Decoded d = decode_scene(scene, 23, {}, "sphere R 80 at 380 mm, wall 650 mm");
  // Growth, wide refinement and the uncertain path all happen here: every detection still has one outcome.
  EXPECT_EQ(d.stats.decoded + d.stats.ambiguous + d.stats.out_of_range + d.stats.inconsistent, d.stats.detected);
  EXPECT_GT(d.stats.grown, 0u);
  EXPECT_LT(d.eval.median_error, 0.5);
  EXPECT_LE(d.eval.outlier_fraction(), 0.005);
  EXPECT_GE(d.eval.decoded_fraction(), 0.9);
  const Decoded alone = decode_scene({sphere(Vec3(0, 0, 380.0), 80.0)}, 24, {}, "sphere R 80 at 380 mm alone");
  EXPECT_LT(alone.eval.median_error, 0.5);
  EXPECT_LE(alone.eval.outlier_fraction(), 0.005);
  EXPECT_GE(alone.eval.decoded_fraction(), 0.9);
}

TEST(DecodeSpeckle, HotPixelsAndMissingDotsMakeNoOutliers) {
  const RenderOptions opt{.noise = true, .hot_pixels = 200, .drop_fraction = 0.1};
  const Decoded plane300 = decode_scene(frontal(300.0), 25, opt, "plane 300 mm, 200 hot pixels, 10% dots missing");
  EXPECT_LE(plane300.eval.outlier_fraction(), 0.005);
  EXPECT_GE(plane300.eval.decoded_fraction(), 0.85);
  const Decoded ball = decode_scene({sphere(Vec3(0, 0, 380.0), 80.0), frontal(650.0)[0]}, 26, opt,
                                    "sphere + wall, 200 hot pixels, 10% dots missing");
  EXPECT_EQ(ball.stats.decoded + ball.stats.ambiguous + ball.stats.out_of_range + ball.stats.inconsistent,
            ball.stats.detected);
  // A hot pixel inside a dim spot shifts it by a few tenths of a pixel, and
  // on the wall at 650 mm (beyond the 250-500 mm the targets are for, but its
  // dots are decoded) a pixel is 30 mm of depth: a few outliers there, none
  // without the hot pixels (SphereBeforeAWall). Counts: bench/README.md,
  // "Margins of the tests".
  EXPECT_LE(ball.eval.outlier_fraction(), 0.01);
}

// ---------------------------------------------------------------- hard light

// The scene's photometry: the module's, with `change` applied.
PhotometryConfig photometry(void (*change)(PhotometryConfig&)) {
  PhotometryConfig p = config().photometry;
  change(p);
  return p;
}

// Bounds in these scenes: errors about twice what they measure (printed),
// and the share of dots missed about twice the measured miss, so that a
// regression fails (bench/README.md, "Margins of the tests").
TEST(DecodeSpeckle, SaturatedSpotsAreAccurateOrDropped) {
  // 8x the laser power: a dot at 300 mm peaks at ~7,500 electrons, ~1,900 DN
  // against the 10-bit top of 1,023, so every spot's centre clips flat.
  RenderOptions opt;
  opt.photometry = photometry([](PhotometryConfig& p) { p.peak_electrons_300mm *= 8.0; });
  const Decoded d = decode_scene(frontal(300.0), 40, opt, "plane 300 mm, 8x laser power (clipped)");
  std::printf("[ decode   ] saturated pixels: %zu\n", d.saturated_pixels);
  EXPECT_GT(d.saturated_pixels, 3000u);  // the clipping happens (two or three pixels a spot)
  // What is decoded is as accurate as unclipped, none > 5 mm off; but
  // clipped spots are lost, so fewer of the decodable dots are decoded.
  EXPECT_LT(d.eval.median_error, 0.26);
  EXPECT_LT(d.eval.p90_error, 0.7);
  EXPECT_EQ(d.eval.outliers, 0u);
  EXPECT_GE(d.eval.decoded_fraction(), 0.64);
  // Near and bright: a sphere whose front is at 220 mm (2.25x brighter
  // again): accurate, no outlier, but fewer of its dots decoded.
  const Decoded near = decode_scene({sphere(Vec3(0, 0, 300.0), 80.0)}, 41, opt, "sphere R 80 at 220-300 mm, 8x laser");
  EXPECT_GT(near.saturated_pixels, 1000u);
  EXPECT_LT(near.eval.median_error, 0.17);
  EXPECT_LT(near.eval.p90_error, 0.55);
  EXPECT_EQ(near.eval.outliers, 0u);
  EXPECT_GE(near.eval.decoded_fraction(), 0.2);
}

TEST(DecodeSpeckle, DarkAlbedoDecodesFewerPointsNotWrongOnes) {
  // Albedo 0.15 (a dark surface at 850 nm): a dot at 300 mm is ~900
  // electrons, its peak pixel ~180 over ~13 electrons of noise: still
  // decoded, no outlier.
  // Bounds about twice the measured (bench/README.md, "Margins of the tests").
  const Decoded d = decode_scene(frontal(300.0, 0.15), 42, {}, "plane 300 mm, albedo 0.15");
  EXPECT_LT(d.eval.median_error, 0.75);
  EXPECT_LT(d.eval.p90_error, 1.9);
  EXPECT_GE(d.eval.decoded_fraction(), 0.98);
  EXPECT_EQ(d.eval.outliers, 0u);
  // Albedo 0.05 at 400 mm: ~170 electrons a dot, at the detection threshold:
  // nothing rather than wrong points.
  const Decoded dark = decode_scene(frontal(400.0, 0.05), 43, {}, "plane 400 mm, albedo 0.05");
  EXPECT_EQ(dark.eval.outliers, 0u);
  EXPECT_LE(dark.eval.decoded, 20u);
}

TEST(DecodeSpeckle, StrongAmbientIr) {
  // 10x the default ambient (sunlight through the band-pass filter): 1,500
  // electrons a pixel, its shot noise ~39 electrons against a dot's ~940
  // peak: noisier, still decoded, no outlier.
  // Bounds about twice the measured (bench/README.md, "Margins of the tests").
  RenderOptions opt;
  opt.photometry = photometry([](PhotometryConfig& p) { p.ambient_electrons *= 10.0; });
  const Decoded d = decode_scene(frontal(300.0), 44, opt, "plane 300 mm, 10x ambient");
  EXPECT_LT(d.eval.median_error, 0.45);
  EXPECT_LT(d.eval.p90_error, 1.1);
  EXPECT_GE(d.eval.decoded_fraction(), 0.98);
  EXPECT_EQ(d.eval.outliers, 0u);
  // The sphere before the wall: most of the sphere's dots decoded, no
  // outlier; the wall's dots at 650 mm drown.
  const Decoded ball =
      decode_scene({sphere(Vec3(0, 0, 380.0), 80.0), frontal(650.0)[0]}, 45, opt, "sphere + wall, 10x ambient");
  EXPECT_LT(ball.eval.median_error, 0.6);
  EXPECT_LT(ball.eval.p90_error, 1.8);
  EXPECT_GE(ball.eval.decoded_fraction(), 0.83);
  EXPECT_LE(ball.eval.outlier_fraction(), 0.005);
}

TEST(DecodeSpeckle, OutOfRangeScenesGiveFewPoints) {
  // The decoder searches 200-700 mm (config/sensor.toml): a plane at 150 mm
  // or 1,000 mm has every dot shifted beyond the disparities it considers.
  // Its dots are seen (over 3,000 detected) and must not become a surface at
  // a wrong depth. The few points it gives are all wrong (matched to a
  // wrong reference dot in range; at 1,000 mm near where faces are): bounded
  // at about twice the measured (bench/README.md, "Margins of the tests") so
  // that it cannot grow unseen; a weakness of the decoder to fix, not a
  // figure to keep.
  const struct {
    double z;
    std::size_t max_points;
  } cases[] = {{150.0, 12}, {1000.0, 100}};
  for (const auto& c : cases) {
    char name[64];
    std::snprintf(name, sizeof name, "plane %.0f mm (out of range)", c.z);
    const Decoded d = decode_scene(frontal(c.z), 46 + static_cast<std::uint64_t>(c.z), {}, name);
    EXPECT_GT(d.stats.detected, 3000u) << c.z;
    EXPECT_LE(d.eval.decoded, c.max_points) << c.z;
    EXPECT_GT(d.stats.out_of_range, d.stats.detected / 4) << c.z;
  }
  // A face-sized sphere beyond the range, before nothing: dim at 820 mm,
  // no point.
  const Decoded far = decode_scene({sphere(Vec3(0, 0, 900.0), 80.0)}, 48, {}, "sphere R 80 at 820 mm");
  EXPECT_LE(far.eval.decoded, 5u);
}

// Confidence against error: a scene with easy and hard dots (a sphere's
// grazing rim, a wall at 520 mm, albedo 0.4): the more confident half of the
// points has the smaller errors, and the least confident quarter carries
// the largest. Bounds at about twice the measured ratios (bench/README.md,
// "Margins of the tests").
TEST(DecodeSpeckle, ConfidenceRanksTheErrors) {
  const Decoded d = decode_scene({sphere(Vec3(0, 0, 380.0), 80.0, 0.4), frontal(520.0, 0.4)[0]}, 49, {},
                                 "sphere R 80 at 380 mm, wall 520 mm, albedo 0.4");
  std::vector<std::pair<int, double>> ce = d.eval.confidence_error;
  ASSERT_GT(ce.size(), 500u);
  std::sort(ce.begin(), ce.end());  // by confidence, then error
  const auto median_of = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const auto band = [&](std::size_t from, std::size_t to) {
    std::vector<double> v;
    for (std::size_t i = from; i < to; ++i) v.push_back(ce[i].second);
    return v;
  };
  const std::size_t n = ce.size();
  const double low = median_of(band(0, n / 2)), high = median_of(band(n - n / 2, n));
  const double low_quarter = median_of(band(0, n / 4)), high_quarter = median_of(band(n - n / 4, n));
  std::printf(
      "[ decode   ] confidence %d..%d (median %d): median |dZ| lower half %.3f mm, upper half %.3f mm; "
      "lowest quarter %.3f, highest quarter %.3f\n",
      ce.front().first, ce.back().first, ce[n / 2].first, low, high, low_quarter, high_quarter);
  EXPECT_LT(ce.front().first + 100, ce.back().first);  // the confidence spreads
  EXPECT_LT(high, 0.65 * low);
  EXPECT_LT(high_quarter, 0.45 * low_quarter);
}

TEST(DecodeSpeckle, BadFramesAreErrorValues) {
  SpeckleDecoder dec(reference());
  auto frame = std::make_unique<IrFrame>();
  auto out = std::make_unique<SparseFrame>();
  std::vector<TruthDot> truth;
  render(config(), pattern(), frontal(300.0), 27, *frame, truth);
  DecodeStats stats;
  ASSERT_TRUE(dec.decode(*frame, *out, &stats).ok());
  EXPECT_GT(out->count, 1000u);

  const auto expect_rejected = [&](IrFrame& f, const char* what) {
    const std::uint64_t before = dec.frames_rejected();
    const Status s = dec.decode(f, *out, &stats);
    EXPECT_FALSE(s.ok()) << what;
    EXPECT_EQ(dec.frames_rejected(), before + 1) << what;
    EXPECT_EQ(out->count, 0u) << what;
    EXPECT_EQ(check(*out), FrameCheck::kOk) << what;
    EXPECT_EQ(stats.detected, 0u) << what;
  };
  frame->width = 320;  // valid header, not the calibration's size
  frame->height = 240;
  expect_rejected(*frame, "size");
  frame->width = 5000;
  expect_rejected(*frame, "width beyond the maximum");
  frame->width = 640;
  frame->height = 480;
  frame->version = 99;
  expect_rejected(*frame, "version");
  frame->version = kIrFrameVersion;
  frame->bits_per_pixel = 12;
  expect_rejected(*frame, "bit depth");
  frame->bits_per_pixel = 10;
  frame->valid = 0;
  expect_rejected(*frame, "not valid");
  frame->valid = 1;
  // Garbage pixels with a valid header decode to something (or nothing), never crash.
  std::mt19937_64 rng(3);
  for (std::size_t i = 0; i < 640 * 480; ++i) frame->pixels[i] = static_cast<std::uint16_t>(rng());
  EXPECT_TRUE(dec.decode(*frame, *out, &stats).ok());
  EXPECT_EQ(check(*out), FrameCheck::kOk);
  // A decoder built on an empty reference refuses every frame.
  SpeckleDecoder empty(ReferencePattern{config(), {}});
  EXPECT_FALSE(empty.decode(*frame, *out).ok());
}

TEST(DecodeSpeckle, DecodeDoesNotAllocate) {
  SpeckleDecoder dec(reference());
  auto frame = std::make_unique<IrFrame>();
  auto out = std::make_unique<SparseFrame>();
  std::vector<TruthDot> truth;
  render(config(), pattern(), {sphere(Vec3(0, 0, 380.0), 80.0), frontal(650.0)[0]}, 28, *frame, truth,
         {.noise = true, .hot_pixels = 50});
  DecodeStats stats;
  const std::size_t before = testing::heap_allocations();
  for (int i = 0; i < 3; ++i) {
    frame->sequence_number = static_cast<std::uint64_t>(i);
    const bool ok = dec.decode(*frame, *out, &stats).ok();
    EXPECT_TRUE(ok);
  }
  const std::size_t after = testing::heap_allocations();
  EXPECT_EQ(after, before);
  EXPECT_GT(out->count, 300u);
}

}  // namespace
}  // namespace sparseface
