#include "eval/eval_registration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "eval/plot.h"
#include "capture/sim/decoded_pairs.h"
#include "eval/progress.h"
#include "eval/stats.h"
#include "io/png.h"

namespace sparseface::eval {
namespace {

using Clock = std::chrono::steady_clock;

double degrees(double radians) { return radians * 180.0 / M_PI; }

std::uint64_t first_identity(RegistrationSet set) {
  return set == RegistrationSet::kStandard ? kStandardSetFirstIdentity : kDifficultSetFirstIdentity;
}

// JSON has no NaN: a method that answered no pair reports null.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

Result<RegistrationEvalReport> evaluate_registration(const FaceModel& model, const RegistrationEvalOptions& o,
                                                     std::vector<std::unique_ptr<RegistrationMethod>>& methods) {
  if (o.pairs == 0) return Error{ErrorCode::kInvalidArgument, "no pairs to evaluate (--pairs 0)"};
  if (methods.empty()) return Error{ErrorCode::kInvalidArgument, "no registration method to evaluate"};
  const FaceSynthesizer synth(model, o.synth);
  RegistrationEvalReport report;
  report.set = o.set;
  report.pairs = o.pairs;
  report.first_identity = o.first_identity.value_or(first_identity(o.set)) + o.first_pair;
  std::vector<std::vector<double>> times(methods.size());
  report.methods.resize(methods.size());
  for (std::size_t m = 0; m < methods.size(); ++m) report.methods[m].method = std::string(methods[m]->name());
  std::vector<double> truth_angles;
  report.decoded_frames = o.decoded_frames;
  std::unique_ptr<DecodedPairMaker> decoded;
  if (o.decoded_frames) {
    auto maker = DecodedPairMaker::create(o.sensor);
    if (!maker) return maker.error();
    decoded = std::move(maker).value();
  }
  std::uint64_t points = 0;

  Progress progress("eval registration " + std::string(to_string(o.set)), o.pairs, o.quiet);
  for (std::uint32_t k = 0; k < o.pairs; ++k) {
    auto pair = decoded ? decoded->make(synth, o.set, report.first_identity + k, o.protocol)
                        : make_registration_pair(synth, o.set, report.first_identity + k, o.protocol);
    if (!pair) return pair.error();
    points += pair->source.count + pair->target.count;
    truth_angles.push_back(degrees(pair->truth.rotation.angle()));
    for (std::size_t m = 0; m < methods.size(); ++m) {
      RegistrationFigures& f = report.methods[m];
      const auto t0 = Clock::now();
      const Result<RigidTransform> estimate = methods[m]->register_pair(pair->source, pair->target);
      const auto t1 = Clock::now();
      times[m].push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      if (!estimate) {
        ++f.errors;
        ++f.failures;
        continue;
      }
      // The protocol's frame: about the target centroid.
      const double rotation = degrees(angle_between(pair->truth.rotation, estimate->rotation));
      const double translation = (pair->truth.translation - estimate->translation_about(pair->centroid)).norm();
      f.rotation_errors_deg.push_back(rotation);
      f.translation_errors_mm.push_back(translation);
      if (!(rotation <= kFailureRotationDeg) || !(translation <= kFailureTranslationMm)) ++f.failures;
    }
    progress.update(k + 1);
  }
  progress.finish();

  report.truth_angle_median_deg = quantile(truth_angles, 0.5);
  report.points_per_frame = static_cast<double>(points) / (2.0 * o.pairs);
  report.frames_decoded = decoded ? decoded->frames() : 0;
  for (std::size_t m = 0; m < methods.size(); ++m) {
    RegistrationFigures& f = report.methods[m];
    f.rotation_mean = mean(f.rotation_errors_deg);
    f.rotation_median = quantile(f.rotation_errors_deg, 0.5);
    f.rotation_p95 = quantile(f.rotation_errors_deg, 0.95);
    f.translation_mean = mean(f.translation_errors_mm);
    f.translation_median = quantile(f.translation_errors_mm, 0.5);
    f.translation_p95 = quantile(f.translation_errors_mm, 0.95);
    f.failure_rate = static_cast<double>(f.failures) / static_cast<double>(o.pairs);
    f.time_mean_ms = mean(times[m]);
    f.time_median_ms = quantile(times[m], 0.5);
  }
  if (!o.png_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.png_dir, ec);
    if (ec) return Error{ErrorCode::kIo, o.png_dir + ": " + ec.message()};
    const std::string path = o.png_dir + "/registration_" + std::string(to_string(o.set)) + "_cdf.png";
    if (Status s = write_registration_png(path, report); !s) return s.error();
  }
  return report;
}

std::string format_table(const RegistrationEvalReport& r) {
  std::ostringstream out;
  char line[320];
  out << "registration, " << to_string(r.set) << " set, " << r.pairs << " pairs (identities " << r.first_identity
      << ".." << r.first_identity + r.pairs - 1 << "), median relative rotation ";
  std::snprintf(line, sizeof line, "%.1f deg; %s frames, %.0f points a frame\n", r.truth_angle_median_deg,
                r.decoded_frames ? "decoded" : "sampled", r.points_per_frame);
  out << line;
  out << "method                 rotation error (deg)         translation error (mm)       failures        time/pair\n"
         "                       mean    median  p95          mean    median  p95          (>5 deg|>5 mm)  mean / "
         "median ms\n";
  for (const RegistrationFigures& f : r.methods) {
    std::snprintf(
        line, sizeof line, "%-20s  %7.3f  %7.3f  %7.3f      %7.3f  %7.3f  %7.3f      %6.2f%% (%u)  %7.3f / %.3f\n",
        f.method.c_str(), f.rotation_mean, f.rotation_median, f.rotation_p95, f.translation_mean, f.translation_median,
        f.translation_p95, 100.0 * f.failure_rate, f.failures, f.time_mean_ms, f.time_median_ms);
    out << line;
    if (f.errors > 0) out << "  (" << f.errors << " pairs returned an error, counted as failures)\n";
  }
  return out.str();
}

std::string format_json(const RegistrationEvalReport& r) {
  nlohmann::json j;
  j["protocol"] = "registration";
  j["set"] = std::string(to_string(r.set));
  j["pairs"] = r.pairs;
  j["first_identity"] = r.first_identity;
  j["truth_angle_median_deg"] = number(r.truth_angle_median_deg);
  j["frames"] = r.decoded_frames ? "decoded" : "sampled";
  j["points_per_frame"] = number(r.points_per_frame);
  j["frames_decoded"] = r.frames_decoded;
  j["failure_thresholds"] = {{"rotation_deg", kFailureRotationDeg}, {"translation_mm", kFailureTranslationMm}};
  j["methods"] = nlohmann::json::array();
  for (const RegistrationFigures& f : r.methods) {
    j["methods"].push_back(
        {{"method", f.method},
         {"rotation_deg",
          {{"mean", number(f.rotation_mean)}, {"median", number(f.rotation_median)}, {"p95", number(f.rotation_p95)}}},
         {"translation_mm",
          {{"mean", number(f.translation_mean)},
           {"median", number(f.translation_median)},
           {"p95", number(f.translation_p95)}}},
         {"failures", f.failures},
         {"errors", f.errors},
         {"failure_rate", f.failure_rate},
         {"time_per_pair_ms", {{"mean", number(f.time_mean_ms)}, {"median", number(f.time_median_ms)}}}});
  }
  return j.dump(2);
}

LineFigure registration_figure(const RegistrationEvalReport& r) {
  // x from 0 to the failure threshold (5 deg, 5 mm), so each curve's height
  // at the right edge is the method's share of successes.
  LineFigure f;
  f.title = "Registration errors, " + std::string(to_string(r.set)) + " set, " + std::to_string(r.pairs) + " pairs" +
            (r.decoded_frames ? ", decoded IR frames" : "") + " (CDF; right edge = failure threshold)";
  LinePanel rotation{"Rotation error",
                     {"rotation error (degrees)", 0.0, kFailureRotationDeg, 1.0},
                     {"share of pairs", 0.0, 1.0, 0.1},
                     {}};
  LinePanel translation{"Translation error",
                        {"translation error (mm)", 0.0, kFailureTranslationMm, 1.0},
                        {"share of pairs", 0.0, 1.0, 0.1},
                        {}};
  for (std::size_t m = 0; m < r.methods.size(); ++m) {
    const RegistrationFigures& fm = r.methods[m];
    rotation.series.push_back(
        cdf_series(fm.method, series_colour(m), fm.rotation_errors_deg, r.pairs, kFailureRotationDeg));
    translation.series.push_back(
        cdf_series(fm.method, series_colour(m), fm.translation_errors_mm, r.pairs, kFailureTranslationMm));
  }
  f.panels = {std::move(rotation), std::move(translation)};
  return f;
}

Status write_registration_png(const std::string& path, const RegistrationEvalReport& r) {
  return write_png(path, registration_figure(r));
}

}  // namespace sparseface::eval
