#include "eval/eval_sensor.h"

#include "eval/plot.h"
#include "eval/progress.h"
#include "eval/stats.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>

#if defined(SPARSEFACE_HAVE_OPENCV_STEREO)
#include "baselines/opencv/opencv_stereo.h"
#endif
#include "eval/previews.h"
#include "capture/decode/speckle_decoder.h"
#include "capture/dot_pattern.h"
#include "capture/sim/ray_caster.h"
#include "capture/sim/sensor_scene.h"
#include "capture/sim/structured_light_simulator.h"
#include "geometry/coordinate_map.h"
#include "geometry/frame_points.h"
#include "io/dataset_format.h"
#include "synth/registration_sets.h"

namespace sparseface::eval {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kOutlierMm = 5.0;

// Per method and distance, what the report summarises.
struct Tally {
  std::vector<double> abs_errors;
  std::vector<double> ms;
  std::uint64_t decoded = 0, outliers = 0;

  // A decoded point: its error is the distance along its ray to the true surface.
  void add_point(const RayCaster& truth, const Eigen::Vector3d& p) {
    ++decoded;
    const double r = p.norm();
    const auto hit = truth.cast(p / r);
    const double error = hit ? std::abs(r - hit->distance) : std::numeric_limits<double>::infinity();
    if (error > kOutlierMm) ++outliers;
    abs_errors.push_back(error);
  }
};

MethodFigures summarise(const std::string& method, const Tally& t, std::uint64_t visible) {
  MethodFigures f;
  f.method = method;
  f.median_abs_error_mm = quantile(t.abs_errors, 0.5);
  f.p95_abs_error_mm = quantile(t.abs_errors, 0.95);
  f.decoded = t.decoded;
  f.outliers = t.outliers;
  f.decoded_share = visible ? static_cast<double>(t.decoded) / static_cast<double>(visible) : 0.0;
  f.outlier_share = t.decoded ? static_cast<double>(t.outliers) / static_cast<double>(t.decoded) : 0.0;
  f.within_5mm_share = visible ? static_cast<double>(t.decoded - t.outliers) / static_cast<double>(visible) : 0.0;
  f.median_ms = quantile(t.ms, 0.5);
  f.p99_ms = quantile(t.ms, 0.99);
  return f;
}

Eigen::Vector3d back_project(const SensorConfig& c, double u, double v, double disparity) {
  const double fb = c.camera.focal_px * c.projector.baseline_mm;
  const double z = 1.0 / (1.0 / c.reference_distance_mm + disparity / fb);
  return {z * (u - c.camera.cx) / c.camera.focal_px, z * (v - c.camera.cy) / c.camera.focal_px, z};
}

Status write_sensor_pngs(const std::filesystem::path& dir, double distance, const IrFrame& frame,
                         const SparseFrame& decoded, const SensorConfig& c) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{ErrorCode::kIo, dir.string() + ": " + ec.message()};
  const int w = static_cast<int>(frame.width), h = static_cast<int>(frame.height);
  // The IR frame, contrast-stretched, with each decoded dot marked in red at its centroid.
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  std::uint16_t max = 1;
  for (int i = 0; i < w * h; ++i) max = std::max(max, frame.pixels[i]);
  for (int i = 0; i < w * h; ++i) {
    const auto g = static_cast<std::uint8_t>(std::min(255.0, 255.0 * std::sqrt(frame.pixels[i] / double(max))));
    rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
  }
  for (std::uint32_t k = 0; k < decoded.count; ++k) {
    const double z = decoded.xyz[k][2];
    const int u =
        static_cast<int>(std::lround(c.camera.focal_px * static_cast<double>(decoded.xyz[k][0]) / z + c.camera.cx));
    const int v =
        static_cast<int>(std::lround(c.camera.focal_px * static_cast<double>(decoded.xyz[k][1]) / z + c.camera.cy));
    if (u < 0 || v < 0 || u >= w || v >= h) continue;
    const std::size_t i = static_cast<std::size_t>(v) * w + u;
    rgb[3 * i] = 255;
    rgb[3 * i + 1] = 40;
    rgb[3 * i + 2] = 40;
  }
  const std::string stem = "sensor_" + std::to_string(static_cast<int>(distance)) + "mm";
  const std::string at = std::to_string(static_cast<int>(distance)) + " mm";
  ImageFigure ir;
  ir.title = "Simulated IR frame at " + at + " with the decoded dots";
  ir.image = {w, h, std::move(rgb)};
  const double tick = w > 600 ? 100.0 : 50.0;
  ir.x = {"u (pixels)", 0.0, double(w), tick};
  ir.y = {"v (pixels, down)", 0.0, double(h), tick};
  ir.legend = {{"decoded dot (its centroid)", {255, 40, 40}}, {"IR intensity, square-root stretch", {150, 150, 150}}};
  if (Status s = write_png(dir / (stem + "_ir_dots.png"), ir); !s) return s;
  const auto points = frame_points(decoded);
  MapGeometry g;
  g.center = PointCloud{points}.centroid().cast<float>();
  return write_depth_map_png(dir / (stem + "_decoded_depth.png"), make_depth_map(points, g),
                             "Depth map of the decoded frame at " + at, g.pixel_mm);
}

}  // namespace

Result<SensorEvalReport> evaluate_sensor(const FaceModel& model, const SensorEvalOptions& o) {
  const SensorConfig& c = o.config;
  const FaceSynthesizer synth(model);
  const StructuredLightSimulator sim(c, make_dot_pattern(c));

  // Calibration: frames of the reference plane (their own noise stream).
  std::vector<IrFrame> plane(o.calibration_frames);  // ~2 MB each; heap, not stack
  ProtocolRng calibration_rng(scan_seed(0, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
  for (IrFrame& f : plane) {
    if (Status s = sim.render_plane(c.reference_distance_mm, calibration_rng, f); !s) return s.error();
  }
  auto reference = calibrate_reference(plane, c);
  if (!reference) return reference.error();
  SpeckleDecoder decoder(*reference);

#if defined(SPARSEFACE_HAVE_OPENCV_STEREO)
  std::unique_ptr<OpenCvStereo> sgbm, bm;
  if (o.compare_opencv) {
    sgbm = std::make_unique<OpenCvStereo>(StereoMatcher::kSgbm, c, plane[0]);
    bm = std::make_unique<OpenCvStereo>(StereoMatcher::kBm, c, plane[0]);
  }
#else
  if (o.compare_opencv) {
    return Error{ErrorCode::kInvalidArgument,
                 "this build has no OpenCV stereo baseline (libopencv-calib3d-dev): run with --no-opencv"};
  }
#endif

  SensorEvalReport report;
  report.frames = o.frames;
  report.first_identity = o.first_identity;
  report.pattern_dots = sim.pattern().directions.size();
  auto frame = std::make_unique<IrFrame>();
  auto decoded = std::make_unique<SparseFrame>();
  std::vector<float> disparity;
  SimTruth truth;
  Progress progress("eval sensor", o.frames * o.distances_mm.size(), o.quiet);
  std::uint64_t done = 0;

  for (double distance : o.distances_mm) {
    Tally ours, tally_sgbm, tally_bm;
    std::uint64_t visible = 0;
    MissedDots missed;
    // Each decoded frame's own checksum (seal(): its header and every point's
    // bytes), frame after frame, for decoded_crc32.
    std::vector<std::uint32_t> frame_checksums;
    for (std::uint32_t i = 0; i < o.frames; ++i) {
      const std::uint64_t s = o.first_identity + i;
      const RenderMesh scene = sensor_scene(synth, s, distance);
      ProtocolRng noise(scan_seed(s, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
      if (Status st = sim.render(scene, noise, *frame, &truth); !st) return st.error();
      frame->sequence_number = i;
      const RayCaster caster(scene, Eigen::Vector3d::Zero());
      for (const DotTruth& d : truth.dots) visible += d.visible ? 1 : 0;

      const auto t0 = Clock::now();
      const Status decode_status = decoder.decode(*frame, *decoded);
      const auto t1 = Clock::now();
      if (!decode_status) return decode_status.error();
      count_missed_dots(truth, *decoded, decoder.last_dots(), decoder.last_outcomes(), c.camera, missed);
      frame_checksums.push_back(decoded->checksum);
      ours.ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      for (std::uint32_t k = 0; k < decoded->count; ++k) {
        ours.add_point(caster, Eigen::Vector3d(decoded->xyz[k][0], decoded->xyz[k][1], decoded->xyz[k][2]));
      }
      if (i == 0 && !o.png_dir.empty()) {
        if (Status st = write_sensor_pngs(o.png_dir, distance, *frame, *decoded, c); !st) return st.error();
      }

#if defined(SPARSEFACE_HAVE_OPENCV_STEREO)
      // OpenCV: disparity sampled at the visible dots' true positions.
      for (auto [matcher, tally] : {std::pair{sgbm.get(), &tally_sgbm}, std::pair{bm.get(), &tally_bm}}) {
        if (matcher == nullptr) continue;
        const auto m0 = Clock::now();
        matcher->compute(*frame, disparity);
        const auto m1 = Clock::now();
        tally->ms.push_back(std::chrono::duration<double, std::milli>(m1 - m0).count());
        for (const DotTruth& d : truth.dots) {
          if (!d.visible) continue;
          const long u = std::lround(d.pixel.x()), v = std::lround(d.pixel.y());
          if (u < 0 || v < 0 || u >= long(frame->width) || v >= long(frame->height)) continue;
          const float disp = disparity[static_cast<std::size_t>(v) * frame->width + static_cast<std::size_t>(u)];
          if (std::isnan(disp)) continue;
          tally->add_point(caster, back_project(c, d.pixel.x(), d.pixel.y(), disp));
        }
      }
#endif
      progress.update(++done);
    }
    DistanceFigures figures;
    figures.distance_mm = distance;
    figures.visible_dots_mean = static_cast<double>(visible) / o.frames;
    figures.visible = visible;
    figures.missed = missed;
    figures.decoded_crc32 = bytes::crc32_of(std::span(reinterpret_cast<const std::uint8_t*>(frame_checksums.data()),
                                                      frame_checksums.size() * sizeof(std::uint32_t)));
    figures.methods.push_back(summarise("sparseface", ours, visible));
#if defined(SPARSEFACE_HAVE_OPENCV_STEREO)
    if (sgbm) figures.methods.push_back(summarise(to_string(StereoMatcher::kSgbm), tally_sgbm, visible));
    if (bm) figures.methods.push_back(summarise(to_string(StereoMatcher::kBm), tally_bm, visible));
#endif
    report.distances.push_back(figures);
  }
  progress.finish();
  return report;
}

std::string format_table(const SensorEvalReport& r) {
  std::ostringstream out;
  char line[256];
  out << "sensor decoding, " << r.frames << " frames per distance (identities " << r.first_identity << ".."
      << r.first_identity + r.frames - 1 << "), pattern of " << r.pattern_dots << " dots\n";
  out << "distance  method        visible  decoded  median|e|  p95|e|   outliers  <= 5 mm  time median  time p99\n";
  for (const DistanceFigures& d : r.distances) {
    for (const MethodFigures& m : d.methods) {
      std::snprintf(line, sizeof line,
                    "%5.0f mm  %-12s  %7.0f  %6.1f%%  %6.3f mm  %6.3f mm  %6.2f%%  %6.1f%%  %8.3f ms  %6.3f ms\n",
                    d.distance_mm, m.method.c_str(), d.visible_dots_mean, 100 * m.decoded_share, m.median_abs_error_mm,
                    m.p95_abs_error_mm, 100 * m.outlier_share, 100 * m.within_5mm_share, m.median_ms, m.p99_ms);
      out << line;
    }
  }
  out << "<= 5 mm: decoded points within 5 mm of the true surface per visible dot (OpenCV's \"decoded\" counts every "
         "visible dot where it has a disparity, right or wrong)\n";
  out << "visible dots sparseface missed, per distance: undetected (dim < 400 e- | brighter), then detected but "
         "ambiguous | out of range | inconsistent | uncertain\n";
  for (const DistanceFigures& d : r.distances) {
    const MissedDots& m = d.missed;
    const double v = d.visible ? 100.0 / static_cast<double>(d.visible) : 0.0;
    std::snprintf(line, sizeof line,
                  "%5.0f mm  %.2f%% missed: undetected %.2f%% | %.2f%%, ambiguous %.2f%%, out of range "
                  "%.2f%%, inconsistent %.2f%%, uncertain %.2f%%\n",
                  d.distance_mm, v * m.total(), v * m.undetected_dim, v * m.undetected_bright, v * m.ambiguous,
                  v * m.out_of_range, v * m.inconsistent, v * m.uncertain);
    out << line;
  }
  return out.str();
}

std::string format_json(const SensorEvalReport& r, const SensorConfig& c) {
  nlohmann::json j;
  j["protocol"] = "sensor";
  j["frames_per_distance"] = r.frames;
  j["first_identity"] = r.first_identity;
  j["pattern_dots"] = r.pattern_dots;
  j["sensor"] = {{"width", c.camera.width},
                 {"height", c.camera.height},
                 {"focal_px", c.camera.focal_px},
                 {"baseline_mm", c.projector.baseline_mm},
                 {"reference_distance_mm", c.reference_distance_mm},
                 {"bits_per_pixel", c.photometry.bits_per_pixel}};
  for (const DistanceFigures& d : r.distances) {
    nlohmann::json jd{{"distance_mm", d.distance_mm}, {"visible_dots_mean", d.visible_dots_mean}};
    jd["sparseface_decoded_crc32"] = d.decoded_crc32;
    const MissedDots& missed = d.missed;
    jd["missed_visible_dots"] = {{"visible", d.visible},
                                 {"undetected_dim", missed.undetected_dim},
                                 {"undetected_bright", missed.undetected_bright},
                                 {"ambiguous", missed.ambiguous},
                                 {"out_of_range", missed.out_of_range},
                                 {"inconsistent", missed.inconsistent},
                                 {"uncertain", missed.uncertain}};
    for (const MethodFigures& m : d.methods) {
      jd["methods"][m.method] = {{"median_abs_error_mm", m.median_abs_error_mm},
                                 {"p95_abs_error_mm", m.p95_abs_error_mm},
                                 {"decoded_share", m.decoded_share},
                                 {"outlier_share", m.outlier_share},
                                 {"within_5mm_share", m.within_5mm_share},
                                 {"decoded", m.decoded},
                                 {"outliers", m.outliers},
                                 {"time_median_ms", m.median_ms},
                                 {"time_p99_ms", m.p99_ms}};
    }
    j["distances"].push_back(jd);
  }
  return j.dump(2);
}

}  // namespace sparseface::eval
