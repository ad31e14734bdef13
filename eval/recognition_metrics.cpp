#include "eval/recognition_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sparseface::eval {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

Error invalid(const std::string& what) { return Error{ErrorCode::kInvalidArgument, "recognition metrics: " + what}; }

bool all_finite(std::span<const float> v) {
  return std::all_of(v.begin(), v.end(), [](float s) { return std::isfinite(s); });
}

Status check_target(double far) {
  if (!(far >= 0.0 && far <= 1.0)) return invalid("a target FAR outside [0, 1]");
  return ok_status();
}

Status check_sorted(const VerificationScores& s) {
  if (s.genuine.empty() || s.impostor.empty()) return invalid("no genuine or no impostor scores");
  if (!std::is_sorted(s.genuine.begin(), s.genuine.end()) || !std::is_sorted(s.impostor.begin(), s.impostor.end()))
    return invalid("verification scores not sorted ascending");
  return ok_status();
}

// How many of the sorted scores are >= threshold.
std::uint64_t count_at_least(std::span<const float> sorted, float threshold) {
  return static_cast<std::uint64_t>(sorted.end() - std::lower_bound(sorted.begin(), sorted.end(), threshold));
}

// ThresholdChoice on sorted impostor scores (not empty, target in [0, 1]).
ThresholdChoice choose_on_sorted(std::span<const float> impostor, double target_far) {
  const std::uint64_t n = impostor.size();
  // The number of impostors that may be accepted. The product is nudged up
  // so that, say, 0.001 * 1000 counts as 1 even when it rounds just below.
  const auto allowed = static_cast<std::uint64_t>(std::floor(target_far * static_cast<double>(n) * (1.0 + 1e-12)));
  ThresholdChoice c;
  c.target_far = target_far;
  c.impostors = n;
  if (allowed >= n) {
    c.threshold = -kInf;
    c.impostors_accepted = n;
    return c;
  }
  // Accepting at most `allowed` means rejecting the (allowed + 1)-th highest
  // score: the smallest such threshold is the next float above it. Its ties
  // are rejected with it, so fewer than `allowed` may be accepted.
  const float v = impostor[n - 1 - allowed];
  c.threshold = std::nextafter(v, kInf);
  c.impostors_accepted = count_at_least(impostor, c.threshold);
  return c;
}

// operating_point on checked scores.
OperatingPoint point_on_sorted(const VerificationScores& scores, double target_far) {
  OperatingPoint op;
  static_cast<ThresholdChoice&>(op) = choose_on_sorted(scores.impostor, target_far);
  op.tar =
      static_cast<double>(count_at_least(scores.genuine, op.threshold)) / static_cast<double>(scores.genuine.size());
  return op;
}

// log P(X <= j) for X ~ Binomial(n, p), 0 < p < 1, j < n. The terms
// C(n, i) p^i (1 - p)^(n - i), i = 0..j, follow from the first by their
// ratios and are summed in log space (a running maximum), so that neither
// (1 - p)^n for n = 1e8 nor C(n, i) under- or overflows, and no lgamma of a
// huge n loses the digits that the difference needs.
double log_binomial_cdf(std::uint64_t j, std::uint64_t n, double p) {
  const double log_odds = std::log(p) - std::log1p(-p);
  double term = static_cast<double>(n) * std::log1p(-p);  // i = 0
  double top = term, sum = 1.0;                           // the sum is of exp(term_i - top)
  for (std::uint64_t i = 0; i < j; ++i) {
    term += std::log(static_cast<double>(n - i) / static_cast<double>(i + 1)) + log_odds;
    if (term > top) {
      sum = sum * std::exp(top - term) + 1.0;
      top = term;
    } else {
      sum += std::exp(term - top);
    }
  }
  return top + std::log(sum);
}

// The p in (0, 1) with P(X <= j; n, p) = target, by bisection: the CDF falls
// as p rises. Stops when the bracket is within 1e-15 of its upper end.
double solve_binomial_cdf(std::uint64_t j, std::uint64_t n, double target) {
  const double log_target = std::log(target);
  double lo = 0.0, hi = 1.0;
  for (int step = 0; step < 400 && hi - lo > 1e-15 * hi; ++step) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (log_binomial_cdf(j, n, mid) > log_target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The axis for percentages from `lowest` to 100: its lower end a multiple of
// 10 below the lowest value (so that curves near 100% are not squashed), the
// tick to suit the range.
Axis percent_axis(std::string label, double lowest) {
  Axis a{std::move(label), 0.0, 100.0, 10.0};
  if (std::isfinite(lowest)) a.min = std::clamp(std::floor((lowest - 1.0) / 10.0) * 10.0, 0.0, 90.0);
  const double range = a.max - a.min;
  a.tick = range >= 50.0 ? 10.0 : range >= 20.0 ? 5.0 : 2.0;
  return a;
}

// A round tick (1, 2 or 5 times a power of ten) giving about `count` ticks over range.
double nice_tick(double range, double count) {
  const double raw = range / count;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * decade >= raw) return m * decade;
  return 10.0 * decade;
}

}  // namespace

Result<VerificationScores> verification_scores(const ScoreMatrix& scores, std::span<const SubjectId> probe_subject,
                                               std::span<const SubjectId> gallery_subject) {
  if (scores.probes == 0) return invalid("no probes");
  if (scores.gallery == 0) return invalid("an empty gallery");
  if (scores.values.size() != scores.probes * scores.gallery)
    return invalid("the score matrix holds " + std::to_string(scores.values.size()) + " values for " +
                   std::to_string(scores.probes) + " x " + std::to_string(scores.gallery));
  if (probe_subject.size() != scores.probes) return invalid("one subject per probe needed");
  if (gallery_subject.size() != scores.gallery) return invalid("one subject per gallery entry needed");
  if (!all_finite(scores.values)) return invalid("a score that is not finite");

  VerificationScores out;
  for (std::size_t p = 0; p < scores.probes; ++p) {
    for (std::size_t g = 0; g < scores.gallery; ++g)
      (probe_subject[p] == gallery_subject[g] ? out.genuine : out.impostor).push_back(scores.at(p, g));
  }
  std::sort(out.genuine.begin(), out.genuine.end());
  std::sort(out.impostor.begin(), out.impostor.end());
  return out;
}

Result<RecognitionResult> recognition_metrics(const ScoreMatrix& scores, std::span<const SubjectId> probe_subject,
                                              std::span<const SubjectId> gallery_subject,
                                              const RecognitionOptions& options) {
  if (options.max_rank == 0) return invalid("a CMC curve to rank 0");
  if (Status s = check_target(options.far); !s) return s.error();
  Result<VerificationScores> pairs = verification_scores(scores, probe_subject, gallery_subject);
  if (!pairs) return pairs.error();
  if (pairs->genuine.empty()) return invalid("no probe's subject is in the gallery");
  if (pairs->impostor.empty()) return invalid("no impostor pairs (a gallery of one subject, probes all of it)");

  RecognitionResult r;
  r.probes = scores.probes;
  r.genuine_pairs = pairs->genuine.size();
  r.impostor_pairs = pairs->impostor.size();

  // Identification: the gallery's subjects, each entry mapped to its subject's index.
  std::vector<SubjectId> subjects(gallery_subject.begin(), gallery_subject.end());
  std::sort(subjects.begin(), subjects.end());
  subjects.erase(std::unique(subjects.begin(), subjects.end()), subjects.end());
  r.gallery_subjects = subjects.size();
  const auto index_of = [&](SubjectId s) {
    return static_cast<std::size_t>(std::lower_bound(subjects.begin(), subjects.end(), s) - subjects.begin());
  };
  std::vector<std::size_t> entry_subject(scores.gallery);
  for (std::size_t g = 0; g < scores.gallery; ++g) entry_subject[g] = index_of(gallery_subject[g]);

  std::vector<std::uint64_t> at_rank(options.max_rank, 0);  // closed-set probes at rank r + 1
  std::vector<float> best(subjects.size());
  for (std::size_t p = 0; p < scores.probes; ++p) {
    const std::size_t own = index_of(probe_subject[p]);
    if (own == subjects.size() || subjects[own] != probe_subject[p]) continue;  // impostor-only probe
    ++r.closed_set_probes;
    std::fill(best.begin(), best.end(), -kInf);
    for (std::size_t g = 0; g < scores.gallery; ++g)
      best[entry_subject[g]] = std::max(best[entry_subject[g]], scores.at(p, g));
    // Ties count against the probe: every other subject at or above its own score ranks above it.
    std::size_t rank = 1;
    for (std::size_t s = 0; s < best.size(); ++s) rank += s != own && best[s] >= best[own];
    if (rank <= options.max_rank) ++at_rank[rank - 1];
  }
  std::uint64_t within = 0;
  for (std::size_t k = 0; k < options.max_rank; ++k) {
    within += at_rank[k];
    r.cmc.push_back(static_cast<double>(within) / static_cast<double>(r.closed_set_probes));
  }
  r.rank1 = r.cmc[0];

  // Verification; the score sets are sorted and not empty, so these cannot fail.
  r.at_far = point_on_sorted(*pairs, options.far);
  r.eer = equal_error_rate(*pairs).value();
  Result<std::vector<OperatingPoint>> roc = roc_curve(*pairs, options.roc_points_per_decade);
  if (!roc) return roc.error();
  r.roc = std::move(roc).value();
  return r;
}

Result<OperatingPoint> operating_point(const VerificationScores& scores, double target_far) {
  if (Status s = check_target(target_far); !s) return s.error();
  if (Status s = check_sorted(scores); !s) return s.error();
  return point_on_sorted(scores, target_far);
}

Result<std::vector<OperatingPoint>> roc_curve(const VerificationScores& scores, int points_per_decade) {
  if (points_per_decade < 1) return invalid("a ROC grid with fewer than one point per decade");
  if (Status s = check_sorted(scores); !s) return s.error();
  const double smallest = 1.0 / static_cast<double>(scores.impostor.size());
  std::vector<double> fars;
  for (int j = 0;; ++j) {
    const double far = std::pow(10.0, -static_cast<double>(j) / points_per_decade);
    if (far < smallest * (1.0 - 1e-9)) break;
    fars.push_back(far);
  }
  if (fars.back() > smallest * (1.0 + 1e-9)) fars.push_back(smallest);
  std::vector<OperatingPoint> roc;
  for (auto it = fars.rbegin(); it != fars.rend(); ++it) roc.push_back(point_on_sorted(scores, *it));
  return roc;
}

Result<EqualErrorRate> equal_error_rate(const VerificationScores& scores) {
  if (Status s = check_sorted(scores); !s) return s.error();
  const std::vector<float>& gen = scores.genuine;
  const std::vector<float>& imp = scores.impostor;
  const auto ng = static_cast<double>(gen.size()), ni = static_cast<double>(imp.size());
  // Thresholds ascending over the distinct scores: at threshold t the FAR is
  // the share of impostors >= t (falling) and the FRR the share of genuine
  // scores < t (rising). The previous vertex starts at t = -infinity.
  double prev_far = 1.0, prev_frr = 0.0;
  std::size_t ig = 0, ii = 0;  // scores below the current threshold
  while (true) {
    const bool more = ig < gen.size() || ii < imp.size();
    float t = 0.0f;
    if (more) {
      t = ig == gen.size() ? imp[ii] : ii == imp.size() ? gen[ig] : std::min(gen[ig], imp[ii]);
    } else {
      t = std::nextafter(std::max(gen.back(), imp.back()), kInf);  // above every score
    }
    const double far = (ni - static_cast<double>(ii)) / ni, frr = static_cast<double>(ig) / ng;
    if (frr >= far) {
      // The crossing of the segment from the previous vertex to this one with FAR = FRR.
      const double d0 = prev_far - prev_frr, d1 = far - frr;  // d0 > 0 >= d1
      const double lambda = d0 / (d0 - d1);
      return EqualErrorRate{prev_far + lambda * (far - prev_far), t};
    }
    prev_far = far;
    prev_frr = frr;
    while (ig < gen.size() && gen[ig] == t) ++ig;
    while (ii < imp.size() && imp[ii] == t) ++ii;
  }
}

Result<ThresholdChoice> choose_threshold(std::span<const float> validation_impostor, double target_far) {
  if (Status s = check_target(target_far); !s) return s.error();
  if (validation_impostor.empty()) return invalid("no validation impostor scores");
  if (!all_finite(validation_impostor)) return invalid("a validation impostor score that is not finite");
  std::vector<float> sorted(validation_impostor.begin(), validation_impostor.end());
  std::sort(sorted.begin(), sorted.end());
  return choose_on_sorted(sorted, target_far);
}

Result<UnlockResult> apply_threshold(std::span<const float> test_genuine, std::span<const float> test_impostor,
                                     float threshold) {
  if (std::isnan(threshold)) return invalid("a NaN threshold");
  if (test_genuine.empty() || test_impostor.empty()) return invalid("no genuine or no impostor attempts");
  if (!all_finite(test_genuine) || !all_finite(test_impostor)) return invalid("a test score that is not finite");
  UnlockResult u;
  u.threshold = threshold;
  u.genuine_attempts = test_genuine.size();
  u.impostor_comparisons = test_impostor.size();
  for (float s : test_genuine) u.false_rejects += s < threshold;
  for (float s : test_impostor) u.false_accepts += s >= threshold;
  u.frr = static_cast<double>(u.false_rejects) / static_cast<double>(u.genuine_attempts);
  u.far = static_cast<double>(u.false_accepts) / static_cast<double>(u.impostor_comparisons);
  u.frr_upper95 = clopper_pearson_upper(u.false_rejects, u.genuine_attempts).value();
  u.far_upper95 = clopper_pearson_upper(u.false_accepts, u.impostor_comparisons).value();
  return u;
}

Result<double> clopper_pearson_upper(std::uint64_t k, std::uint64_t n, double alpha) {
  if (n == 0) return invalid("a confidence bound over no trials");
  if (k > n) return invalid("more events than trials");
  if (!(alpha > 0.0 && alpha < 1.0)) return invalid("alpha outside (0, 1)");
  if (k == n) return 1.0;
  // (1 - p)^n = alpha, solved without the rounding of 1 - (something near 1).
  if (k == 0) return -std::expm1(std::log(alpha) / static_cast<double>(n));
  // Sum the shorter tail: with X ~ Bin(n, p) and Y = n - X ~ Bin(n, 1 - p),
  // P(X <= k; p) = alpha is P(Y <= n - k - 1; 1 - p) = 1 - alpha.
  if (k <= n - 1 - k) return solve_binomial_cdf(k, n, alpha);
  return 1.0 - solve_binomial_cdf(n - 1 - k, n, 1.0 - alpha);
}

LineFigure cmc_figure(std::string title, std::span<const NamedRecognition> methods) {
  std::size_t ranks = 2;
  double lowest = std::numeric_limits<double>::infinity();
  for (const NamedRecognition& m : methods) {
    ranks = std::max(ranks, m.result->cmc.size());
    for (double v : m.result->cmc) lowest = std::min(lowest, 100.0 * v);
  }
  // Member by member: GCC 12 sees an uninitialised string in the aggregate form.
  LinePanel panel;
  panel.title = "CMC";
  panel.x = {"rank", 1.0, static_cast<double>(ranks), 1.0};
  panel.y = percent_axis("identification rate (%)", lowest);
  for (std::size_t i = 0; i < methods.size(); ++i) {
    Series s{methods[i].name, series_colour(i), {}};
    const std::vector<double>& cmc = methods[i].result->cmc;
    for (std::size_t k = 0; k < cmc.size(); ++k) s.points.emplace_back(static_cast<double>(k + 1), 100.0 * cmc[k]);
    panel.series.push_back(std::move(s));
  }
  return LineFigure{std::move(title), {std::move(panel)}};
}

LineFigure roc_figure(std::string title, std::span<const NamedRecognition> methods) {
  double left = -1.0;  // at least one decade
  double lowest = std::numeric_limits<double>::infinity();
  for (const NamedRecognition& m : methods) {
    for (const OperatingPoint& p : m.result->roc) {
      if (!(p.target_far > 0.0)) continue;
      left = std::min(left, std::floor(std::log10(p.target_far) + 1e-9));
      lowest = std::min(lowest, 100.0 * p.tar);
    }
  }
  LinePanel panel;
  panel.title = "ROC";
  panel.x = {"false accept rate (log10)", left, 0.0, 1.0};
  panel.y = percent_axis("true accept rate (%)", lowest);
  for (std::size_t i = 0; i < methods.size(); ++i) {
    Series s{methods[i].name, series_colour(i), {}};
    // Steps: the TAR at a FAR holds from one grid point to the next.
    for (const OperatingPoint& p : methods[i].result->roc) {
      if (!(p.target_far > 0.0)) continue;
      const double x = std::log10(p.target_far), y = 100.0 * p.tar;
      if (!s.points.empty()) s.points.emplace_back(x, s.points.back().second);
      s.points.emplace_back(x, y);
    }
    panel.series.push_back(std::move(s));
  }
  return LineFigure{std::move(title), {std::move(panel)}};
}

LineFigure score_histogram_figure(std::string title, std::span<const float> genuine, std::span<const float> impostor,
                                  float threshold, int bins) {
  bins = std::max(bins, 1);
  // The range covers both sets and the threshold (where they are finite).
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::span<const float> set : {genuine, impostor, std::span<const float>(&threshold, 1)}) {
    for (float s : set) {
      if (!std::isfinite(s)) continue;
      lo = std::min(lo, static_cast<double>(s));
      hi = std::max(hi, static_cast<double>(s));
    }
  }
  if (!std::isfinite(lo)) lo = hi = 0.0;
  if (hi - lo < 1e-6) {
    lo -= 0.5;
    hi += 0.5;
  }
  // A bin's width of margin each side, so that the outermost bins stand clear of the frame.
  const double margin = (hi - lo) / bins;
  lo -= margin;
  hi += margin;
  const double width = (hi - lo) / bins;

  // The outline of a histogram: up and down the bins' edges, in % of the set.
  double top = 0.0;
  const auto outline = [&](std::string name, std::size_t colour, std::span<const float> set) {
    std::vector<std::uint64_t> counts(static_cast<std::size_t>(bins), 0);
    for (float s : set) {
      if (!std::isfinite(s)) continue;
      const auto b = static_cast<long>(std::floor((static_cast<double>(s) - lo) / width));
      ++counts[static_cast<std::size_t>(std::clamp(b, 0L, static_cast<long>(bins - 1)))];
    }
    Series series{std::move(name), series_colour(colour), {{lo, 0.0}}};
    for (int b = 0; b < bins; ++b) {
      const double share =
          set.empty() ? 0.0 : 100.0 * static_cast<double>(counts[static_cast<std::size_t>(b)]) / double(set.size());
      top = std::max(top, share);
      series.points.emplace_back(lo + b * width, share);
      series.points.emplace_back(lo + (b + 1) * width, share);
    }
    series.points.emplace_back(hi, 0.0);
    return series;
  };
  LinePanel panel;
  panel.title = "Score distributions";
  panel.series.push_back(outline("genuine", 2, genuine));
  panel.series.push_back(outline("impostor", 0, impostor));
  panel.x = {"cosine similarity", lo, hi, nice_tick(hi - lo, 8.0)};
  const double y_max = top > 0.0 ? top * 1.1 : 1.0;
  panel.y = {"share of the set per bin (%)", 0.0, y_max, nice_tick(y_max, 6.0)};
  // The same bins in log10 of the share, so that the tails near the
  // threshold show: empty bins sit on the floor, a tenth of one score of the
  // larger set.
  const double n_max = static_cast<double>(std::max<std::size_t>({genuine.size(), impostor.size(), 1}));
  const double floor_log = std::log10(100.0 / n_max) - 1.0;
  LinePanel log_panel;
  log_panel.title = "Score distributions, log scale";
  for (const Series& linear : panel.series) {
    Series series{linear.name, linear.colour, {}};
    for (const auto& [x, share] : linear.points)
      series.points.emplace_back(x, share > 0.0 ? std::max(std::log10(share), floor_log) : floor_log);
    log_panel.series.push_back(std::move(series));
  }
  log_panel.x = panel.x;
  const double log_top = std::ceil(std::log10(std::max(top, 1e-12)) + 0.1);
  log_panel.y = {"share of the set per bin (log10 %)", std::floor(floor_log), log_top, 1.0};
  char name[48];
  std::snprintf(name, sizeof name, "threshold %.4f", static_cast<double>(threshold));
  const auto t = static_cast<double>(threshold);
  panel.series.push_back({name, {0, 0, 0}, {{t, 0.0}, {t, y_max}}});
  log_panel.series.push_back({name, {0, 0, 0}, {{t, log_panel.y.min}, {t, log_panel.y.max}}});
  return LineFigure{std::move(title), {std::move(panel), std::move(log_panel)}};
}

}  // namespace sparseface::eval
