// Recognition and unlock metrics (PROTOCOLS.md, "Recognition" and "Unlock").
// Recognition: identification (rank-1, the CMC curve) and verification (the
// ROC, TAR at a FAR, the EER) from a probe x gallery matrix of similarities.
// Unlock: a decision threshold chosen on validation impostors for a target
// FAR, applied to test attempts, with one-sided 95% Clopper-Pearson upper
// bounds on the error rates (a FAR measured as 0 in a million is not 0).
// And their plots (eval/plot.h).
//
// Everywhere a comparison is accepted when its score >= the threshold, and
// ties are counted against the method: a wrong subject that ties the right
// one ranks above it, and a genuine score that ties the impostor score that
// sets the threshold is rejected with it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "eval/plot.h"

namespace sparseface::eval {

using SubjectId = std::uint64_t;

// The similarities (cosines of the embeddings) of every probe (row) to every
// gallery entry (column).
struct ScoreMatrix {
  std::size_t probes = 0, gallery = 0;
  std::vector<float> values;  // row-major: values[p * gallery + g]
  float at(std::size_t p, std::size_t g) const { return values[p * gallery + g]; }
};

// A threshold chosen for a target FAR on a set of impostor scores: the
// smallest threshold at which at most floor(target_far * impostors) of them
// are accepted (the largest accepted share <= target_far, up to the rounding
// of that product). It lies just above an impostor score (the next float), so
// that this score and any tie of it are rejected; -infinity when every
// impostor may be accepted (target_far = 1).
struct ThresholdChoice {
  double target_far = 0.0;
  float threshold = 0.0f;  // accept when score >= threshold
  std::uint64_t impostors_accepted = 0, impostors = 0;
  double far() const { return impostors ? double(impostors_accepted) / double(impostors) : 0.0; }
};

// A threshold chosen as above, with the share of genuine scores it accepts.
struct OperatingPoint : ThresholdChoice {
  double tar = 0.0;
};

// The rate where the false accept and false reject rates are equal: where
// the ROC's polyline (FAR against FRR, one vertex per distinct threshold)
// crosses FAR = FRR. `threshold` is the smallest threshold at which the FRR
// has reached the FAR (the crossing's upper vertex).
struct EqualErrorRate {
  double rate = 0.0;
  float threshold = 0.0f;
};

// The genuine (same subject) and impostor (different subjects) scores of a
// verification, each sorted ascending (what the functions below read).
struct VerificationScores {
  std::vector<float> genuine, impostor;
};

struct RecognitionOptions {
  std::size_t max_rank = 10;       // the CMC curve's last rank
  double far = 0.001;              // report the TAR at this FAR
  int roc_points_per_decade = 10;  // the ROC's FAR grid (roc_curve)
};

struct RecognitionResult {
  std::size_t probes = 0;
  std::size_t closed_set_probes = 0;  // probes whose subject is in the gallery
  std::size_t gallery_subjects = 0;   // distinct subjects among the gallery entries
  std::uint64_t genuine_pairs = 0, impostor_pairs = 0;
  double rank1 = 0.0;       // = cmc[0]
  std::vector<double> cmc;  // cmc[r - 1]: share of closed-set probes identified within rank r, r = 1..max_rank
  OperatingPoint at_far;    // at options.far
  EqualErrorRate eer;
  std::vector<OperatingPoint> roc;  // TAR at each FAR of a log grid, ascending FAR (roc_curve)
};

// The pairs of a score matrix, sorted: every probe against every gallery
// entry. Probes whose subject has no gallery entry give impostor pairs only.
// kInvalidArgument when the sizes disagree, the gallery or the probe set is
// empty, or a score is not finite.
Result<VerificationScores> verification_scores(const ScoreMatrix& scores, std::span<const SubjectId> probe_subject,
                                               std::span<const SubjectId> gallery_subject);

// The protocol's recognition metrics. Identification is closed-set: over the
// probes whose subject is in the gallery, each gallery subject scored by its
// best entry (a subject may have several), the probe's rank being 1 + the
// number of other subjects scoring at least as high as its own. Verification
// is over all probe-gallery pairs (verification_scores). The errors of
// verification_scores, and kInvalidArgument when there is no closed-set probe
// or no impostor pair, max_rank is 0 or options.far is outside [0, 1].
Result<RecognitionResult> recognition_metrics(const ScoreMatrix& scores, std::span<const SubjectId> probe_subject,
                                              std::span<const SubjectId> gallery_subject,
                                              const RecognitionOptions& options = {});

// The threshold for target_far on sorted scores (ThresholdChoice) and the TAR
// there; O(log n). kInvalidArgument for a target outside [0, 1], or score
// sets that are empty or unsorted.
Result<OperatingPoint> operating_point(const VerificationScores& scores, double target_far);

// The ROC as TAR against FAR: operating_point at target FARs from
// 1 / impostors (the smallest a measurement resolves) to 1, points_per_decade
// of them evenly spaced in log10(FAR) down from 1, ascending. Between grid
// points the TAR at a FAR is a step function of it. Errors as operating_point,
// and for points_per_decade < 1.
Result<std::vector<OperatingPoint>> roc_curve(const VerificationScores& scores, int points_per_decade = 10);

// O(genuine + impostors). Errors as operating_point.
Result<EqualErrorRate> equal_error_rate(const VerificationScores& scores);

// Unlock, step 1: the threshold for target_far on the validation impostor
// scores (unsorted; sorted here, once). kInvalidArgument for no scores, a
// score that is not finite, or a target outside [0, 1].
Result<ThresholdChoice> choose_threshold(std::span<const float> validation_impostor, double target_far);

// Unlock, step 2: a threshold applied to the test attempts.
struct UnlockResult {
  float threshold = 0.0f;
  std::uint64_t genuine_attempts = 0, false_rejects = 0;
  std::uint64_t impostor_comparisons = 0, false_accepts = 0;
  double frr = 0.0, far = 0.0;
  // One-sided 95% Clopper-Pearson upper bounds (clopper_pearson_upper).
  double frr_upper95 = 0.0, far_upper95 = 0.0;
};

// kInvalidArgument for an empty score set, a score that is not finite, or a
// NaN threshold. O(genuine + impostors), no sorting.
Result<UnlockResult> apply_threshold(std::span<const float> test_genuine, std::span<const float> test_impostor,
                                     float threshold);

// The one-sided upper confidence bound of a binomial rate after k events in n
// trials (Clopper-Pearson): the p at which P(X <= k; n, p) = alpha, so that
// rates above it would show k or fewer events less often than alpha. For
// k = 0 it is 1 - alpha^(1/n); for k = n, 1. Otherwise the CDF is summed in
// log space and solved by bisection, to near double precision for n up to
// 1e8 and beyond; each bisection step costs O(min(k, n - k)).
// kInvalidArgument for n = 0, k > n, or alpha outside (0, 1).
Result<double> clopper_pearson_upper(std::uint64_t k, std::uint64_t n, double alpha = 0.05);

// A method's results under its legend name, for the plots (borrowed; not null).
struct NamedRecognition {
  std::string name;
  const RecognitionResult* result = nullptr;
};

// CMC curves: identification rate (%) against rank 1..max_rank.
LineFigure cmc_figure(std::string title, std::span<const NamedRecognition> methods);
// ROC curves: TAR (%) against log10(FAR) (plot.h has no log axes), from each
// result's roc.
LineFigure roc_figure(std::string title, std::span<const NamedRecognition> methods);
// The genuine and impostor score distributions as histogram outlines, each
// as the share of its own set per bin (so that a million impostors and a
// hundred genuine attempts show on one axis), and the threshold as a
// vertical line.
LineFigure score_histogram_figure(std::string title, std::span<const float> genuine, std::span<const float> impostor,
                                  float threshold, int bins = 40);

}  // namespace sparseface::eval
