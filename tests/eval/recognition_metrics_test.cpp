// The recognition and unlock metrics against hand-computed ground truth: a
// small score matrix whose ranks, CMC, operating points and EER are worked out
// below; the tie rule, impostor-only probes and several gallery entries per
// subject; a threshold chosen on one score set and applied to another; the
// Clopper-Pearson bound against values computed independently at high
// precision; the refusals of wrong inputs; and the plots rendering.
#include "eval/recognition_metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "common/scratch_dir.h"

namespace sparseface::eval {
namespace {

constexpr SubjectId kA = 10, kB = 20, kC = 30, kD = 40, kE = 50;

// Gallery: one entry each of A, B, C, D. Probes of A, B, C, D and one of E,
// who has no gallery entry.
//   probe A: own 0.9, best other 0.3           -> rank 1
//   probe B: own 0.5, A 0.6 above it           -> rank 2
//   probe C: own 0.3, A 0.7, D 0.65, B 0.4     -> rank 4
//   probe D: own 0.8, best other 0.4           -> rank 1
// CMC over the 4 closed-set probes: 2/4, 3/4, 3/4, then 4/4.
// Genuine scores (4): 0.3 0.5 0.8 0.9. Impostor scores (16), descending:
//   0.7 0.65 0.6 0.55 0.45 0.4 0.4 0.35 0.3 0.25 0.2 0.2 0.15 0.1 0.1 0.0
ScoreMatrix small_matrix() {
  return {5,
          4,
          {
              0.9f,  0.1f,  0.2f,  0.3f,   // A
              0.6f,  0.5f,  0.1f,  0.0f,   // B
              0.7f,  0.4f,  0.3f,  0.65f,  // C
              0.2f,  0.35f, 0.4f,  0.8f,   // D
              0.45f, 0.55f, 0.25f, 0.15f   // E, impostor only
          }};
}
const std::vector<SubjectId> kProbes{kA, kB, kC, kD, kE};
const std::vector<SubjectId> kGallery{kA, kB, kC, kD};

float above(float v) { return std::nextafter(v, std::numeric_limits<float>::infinity()); }

TEST(RecognitionMetrics, SmallMatrixGivesTheHandComputedFigures) {
  RecognitionOptions o;
  o.max_rank = 3;
  o.far = 1.0 / 16.0;
  const Result<RecognitionResult> r = recognition_metrics(small_matrix(), kProbes, kGallery, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->probes, 5u);
  EXPECT_EQ(r->closed_set_probes, 4u);
  EXPECT_EQ(r->gallery_subjects, 4u);
  EXPECT_EQ(r->genuine_pairs, 4u);
  EXPECT_EQ(r->impostor_pairs, 16u);
  EXPECT_EQ(r->cmc, (std::vector<double>{0.5, 0.75, 0.75}));
  EXPECT_EQ(r->rank1, 0.5);

  // FAR 1/16: one impostor may pass; the threshold is just above the second
  // highest (0.65), passing 0.7 only, and the genuine 0.8 and 0.9.
  EXPECT_EQ(r->at_far.threshold, above(0.65f));
  EXPECT_EQ(r->at_far.impostors_accepted, 1u);
  EXPECT_EQ(r->at_far.impostors, 16u);
  EXPECT_EQ(r->at_far.far(), 1.0 / 16.0);
  EXPECT_EQ(r->at_far.tar, 0.5);

  // EER: at threshold 0.5 the FRR (0.3 rejected: 1/4) meets the FAR (0.7,
  // 0.65, 0.6, 0.55 accepted: 4/16); at 0.45 the FRR is still below (1/4 < 5/16).
  EXPECT_DOUBLE_EQ(r->eer.rate, 0.25);
  EXPECT_EQ(r->eer.threshold, 0.5f);

  // The ROC: from FAR 1/16 to 1, ascending, at least points_per_decade per decade.
  ASSERT_GE(r->roc.size(), 12u);
  EXPECT_DOUBLE_EQ(r->roc.front().target_far, 1.0 / 16.0);
  EXPECT_EQ(r->roc.back().target_far, 1.0);
  EXPECT_EQ(r->roc.back().tar, 1.0);
  EXPECT_EQ(r->roc.back().threshold, -std::numeric_limits<float>::infinity());
  for (std::size_t i = 1; i < r->roc.size(); ++i) {
    EXPECT_GT(r->roc[i].target_far, r->roc[i - 1].target_far);
    EXPECT_GE(r->roc[i].tar, r->roc[i - 1].tar);
    EXPECT_LE(r->roc[i].far(), r->roc[i].target_far);
  }

  // The default CMC runs to rank 10, reaching 1 at rank 4.
  const Result<RecognitionResult> full = recognition_metrics(small_matrix(), kProbes, kGallery);
  ASSERT_TRUE(full);
  ASSERT_EQ(full->cmc.size(), 10u);
  EXPECT_EQ(full->cmc[2], 0.75);
  for (std::size_t k = 3; k < 10; ++k) EXPECT_EQ(full->cmc[k], 1.0);
  // FAR 0.001 of 16 impostors: none may pass.
  EXPECT_EQ(full->at_far.threshold, above(0.7f));
  EXPECT_EQ(full->at_far.impostors_accepted, 0u);
  EXPECT_EQ(full->at_far.tar, 0.5);
}

TEST(RecognitionMetrics, OperatingPointsRejectTiesOfTheImpostorThatSetsTheThreshold) {
  const Result<VerificationScores> s = verification_scores(small_matrix(), kProbes, kGallery);
  ASSERT_TRUE(s);
  struct Case {
    double far;
    float threshold;
    std::uint64_t accepted;
    double tar;
  };
  // FAR 0.2: 3 may pass (0.7 0.65 0.6); 0.55 is rejected.
  // FAR 0.4: 6 may pass, but the 6th and 7th tie at 0.4: both rejected, 5 pass.
  // FAR 0.5: 8 pass; the 9th, 0.3, ties the genuine 0.3, which is rejected with it.
  for (const Case& c : {Case{0.2, above(0.55f), 3, 0.5}, Case{0.4, above(0.4f), 5, 0.75},
                        Case{0.5, above(0.3f), 8, 0.75}, Case{0.0, above(0.7f), 0, 0.5}}) {
    const Result<OperatingPoint> op = operating_point(*s, c.far);
    ASSERT_TRUE(op) << c.far;
    EXPECT_EQ(op->threshold, c.threshold) << c.far;
    EXPECT_EQ(op->impostors_accepted, c.accepted) << c.far;
    EXPECT_EQ(op->tar, c.tar) << c.far;
  }
}

TEST(RecognitionMetrics, OperatingPointsMatchABruteForceCountOnTiedRandomScores) {
  // Scores on a coarse grid, so that many tie.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> level(0, 40);
  std::vector<float> genuine, impostor;
  for (int i = 0; i < 300; ++i) genuine.push_back(static_cast<float>(level(rng) + 20) / 60.0f);
  for (int i = 0; i < 5000; ++i) impostor.push_back(static_cast<float>(level(rng)) / 60.0f);
  const VerificationScores s{[&] {
                               auto g = genuine;
                               std::sort(g.begin(), g.end());
                               return g;
                             }(),
                             [&] {
                               auto m = impostor;
                               std::sort(m.begin(), m.end());
                               return m;
                             }()};
  for (double far : {0.0, 0.0002, 0.001, 0.01, 0.05, 0.3, 0.9, 1.0}) {
    const Result<OperatingPoint> op = operating_point(s, far);
    ASSERT_TRUE(op);
    const auto accepted = static_cast<std::uint64_t>(
        std::count_if(impostor.begin(), impostor.end(), [&](float v) { return v >= op->threshold; }));
    const auto genuine_accepted =
        std::count_if(genuine.begin(), genuine.end(), [&](float v) { return v >= op->threshold; });
    EXPECT_EQ(op->impostors_accepted, accepted) << far;
    EXPECT_LE(static_cast<double>(accepted), far * 5000.0 + 1e-9) << far;
    EXPECT_DOUBLE_EQ(op->tar, static_cast<double>(genuine_accepted) / 300.0) << far;
    // The smallest such threshold: one float lower accepts too many.
    if (op->threshold > -std::numeric_limits<float>::infinity()) {
      const float lower = std::nextafter(op->threshold, -std::numeric_limits<float>::infinity());
      const auto more = std::count_if(impostor.begin(), impostor.end(), [&](float v) { return v >= lower; });
      EXPECT_GT(static_cast<double>(more), far * 5000.0) << far;
    }
  }
  // choose_threshold on the unsorted set agrees.
  const Result<ThresholdChoice> c = choose_threshold(impostor, 0.01);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->threshold, operating_point(s, 0.01)->threshold);
}

TEST(RecognitionMetrics, EqualErrorRateInterpolatesBetweenVertices) {
  // Thresholds 0.5 (FAR 1/2, FRR 1/3) and 0.6 (FAR 0, FRR 1/3): the segment
  // crosses FAR = FRR at 1/3.
  const Result<EqualErrorRate> e = equal_error_rate({{0.4f, 0.6f, 0.8f}, {0.1f, 0.5f}});
  ASSERT_TRUE(e);
  EXPECT_DOUBLE_EQ(e->rate, 1.0 / 3.0);
  EXPECT_EQ(e->threshold, 0.6f);
  // Separated sets: 0.
  const Result<EqualErrorRate> zero = equal_error_rate({{0.8f, 0.9f}, {0.1f, 0.2f}});
  ASSERT_TRUE(zero);
  EXPECT_EQ(zero->rate, 0.0);
  EXPECT_EQ(zero->threshold, 0.8f);
  // Identical sets: 1/2, only above every score.
  const Result<EqualErrorRate> half = equal_error_rate({{0.5f}, {0.5f}});
  ASSERT_TRUE(half);
  EXPECT_DOUBLE_EQ(half->rate, 0.5);
  EXPECT_EQ(half->threshold, above(0.5f));
}

TEST(RecognitionMetrics, TiesWithAWrongSubjectRankBelowIt) {
  const std::vector<SubjectId> gallery{kA, kB, kC};
  const std::vector<SubjectId> probe{kA};
  const Result<RecognitionResult> one_tie = recognition_metrics({1, 3, {0.5f, 0.5f, 0.4f}}, probe, gallery);
  ASSERT_TRUE(one_tie);
  EXPECT_EQ(one_tie->cmc[0], 0.0);
  EXPECT_EQ(one_tie->cmc[1], 1.0);
  const Result<RecognitionResult> two_ties = recognition_metrics({1, 3, {0.5f, 0.5f, 0.5f}}, probe, gallery);
  ASSERT_TRUE(two_ties);
  EXPECT_EQ(two_ties->cmc[1], 0.0);
  EXPECT_EQ(two_ties->cmc[2], 1.0);
}

TEST(RecognitionMetrics, ImpostorOnlyProbesAddImpostorPairsAndLeaveIdentificationAlone) {
  const ScoreMatrix all = small_matrix();
  ScoreMatrix closed = all;
  closed.probes = 4;
  closed.values.resize(16);
  const std::vector<SubjectId> closed_probes(kProbes.begin(), kProbes.begin() + 4);
  const Result<RecognitionResult> with = recognition_metrics(all, kProbes, kGallery);
  const Result<RecognitionResult> without = recognition_metrics(closed, closed_probes, kGallery);
  ASSERT_TRUE(with);
  ASSERT_TRUE(without);
  EXPECT_EQ(with->cmc, without->cmc);
  EXPECT_EQ(with->closed_set_probes, without->closed_set_probes);
  EXPECT_EQ(with->genuine_pairs, without->genuine_pairs);
  EXPECT_EQ(with->impostor_pairs, without->impostor_pairs + 4);
  // Every pair of an impostor-only probe is an impostor pair.
  const Result<VerificationScores> only =
      verification_scores({1, 4, {0.45f, 0.55f, 0.25f, 0.15f}}, std::vector<SubjectId>{kE}, kGallery);
  ASSERT_TRUE(only);
  EXPECT_TRUE(only->genuine.empty());
  EXPECT_EQ(only->impostor, (std::vector<float>{0.15f, 0.25f, 0.45f, 0.55f}));
}

TEST(RecognitionMetrics, ASubjectWithSeveralGalleryEntriesScoresByItsBest) {
  const std::vector<SubjectId> gallery{kA, kA, kB};
  const std::vector<SubjectId> probes{kA, kB};
  // Probe A: best A entry 0.9 over B's 0.5: rank 1. Probe B: A's best 0.6
  // over its own 0.5: rank 2 (A counted once, not for each entry).
  const ScoreMatrix m{2, 3, {0.2f, 0.9f, 0.5f, 0.6f, 0.55f, 0.5f}};
  const Result<RecognitionResult> r = recognition_metrics(m, probes, gallery);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->gallery_subjects, 2u);
  EXPECT_EQ(r->cmc[0], 0.5);
  EXPECT_EQ(r->cmc[1], 1.0);
  // Verification is per entry: probe A pairs with both A entries.
  EXPECT_EQ(r->genuine_pairs, 3u);
  EXPECT_EQ(r->impostor_pairs, 3u);
}

TEST(UnlockMetrics, ThresholdChosenOnValidationIsAppliedToTest) {
  // Validation impostors 0.05, 0.15, ..., 0.95; FAR 0.1 lets one pass: the
  // threshold is just above 0.85.
  std::vector<float> validation;
  for (int i = 0; i < 10; ++i) validation.push_back(0.05f + 0.1f * static_cast<float>(i));
  std::reverse(validation.begin(), validation.end());  // unsorted input is fine
  const Result<ThresholdChoice> c = choose_threshold(validation, 0.1);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->threshold, above(validation[1]));
  EXPECT_EQ(c->impostors_accepted, 1u);
  EXPECT_EQ(c->impostors, 10u);

  // Test: genuine 0.9 and 0.86 pass; validation[1] itself (0.85) and 0.5
  // are rejected. Impostors 0.95 and 0.9 pass.
  const std::vector<float> genuine{0.9f, 0.86f, validation[1], 0.5f};
  const std::vector<float> impostor{0.95f, 0.9f, 0.2f, validation[1], 0.1f};
  const Result<UnlockResult> u = apply_threshold(genuine, impostor, c->threshold);
  ASSERT_TRUE(u);
  EXPECT_EQ(u->threshold, c->threshold);
  EXPECT_EQ(u->genuine_attempts, 4u);
  EXPECT_EQ(u->false_rejects, 2u);
  EXPECT_EQ(u->impostor_comparisons, 5u);
  EXPECT_EQ(u->false_accepts, 2u);
  EXPECT_EQ(u->frr, 0.5);
  EXPECT_EQ(u->far, 0.4);
  // Clopper-Pearson upper bounds for 2 of 4 and 2 of 5 (mpmath, 60 digits).
  EXPECT_NEAR(u->frr_upper95, 0.90238853711358566, 1e-12);
  EXPECT_NEAR(u->far_upper95, 0.81074462256222921, 1e-12);

  // Accepting everything: FAR 1 gives -infinity, and every attempt passes.
  const Result<ThresholdChoice> all = choose_threshold(validation, 1.0);
  ASSERT_TRUE(all);
  EXPECT_EQ(all->threshold, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(all->impostors_accepted, 10u);
  const Result<UnlockResult> open = apply_threshold(genuine, impostor, all->threshold);
  ASSERT_TRUE(open);
  EXPECT_EQ(open->false_rejects, 0u);
  EXPECT_EQ(open->false_accepts, 5u);
  EXPECT_EQ(open->far_upper95, 1.0);
}

TEST(UnlockMetrics, ClopperPearsonMatchesHighPrecisionValues) {
  // Reference values: bisection on the binomial CDF summed exactly in
  // mpmath at 60 digits (and, where mpmath's incomplete beta converges,
  // checked with it: I_p(k + 1, n - k) = 0.95 at the bound).
  struct Case {
    std::uint64_t k, n;
    double upper;
  };
  for (const Case& c : {
           Case{0, 1'000'000, 2.9957277863525444e-6},
           Case{0, 100'000'000, 2.9957322286819322e-8},
           Case{1, 100, 0.046559811453538946},
           Case{5, 1000, 0.010484076911415654},
           Case{3, 10, 0.60662421610541343},
           Case{50, 100, 0.58637828536908824},
           Case{9, 10, 0.9948838031081763},
           Case{19, 20, 0.99743862122346972},
           Case{999, 1000, 0.99994870802109098},
           Case{1, 100'000'000, 4.743864429588649e-8},
           Case{10, 10'000'000, 1.6962213330987485e-6},
           Case{1000, 100'000'000, 1.0536028397505699e-5},
       }) {
    const Result<double> u = clopper_pearson_upper(c.k, c.n);
    ASSERT_TRUE(u) << c.k << " of " << c.n;
    EXPECT_NEAR(*u / c.upper, 1.0, 1e-10) << c.k << " of " << c.n;
  }
  EXPECT_EQ(*clopper_pearson_upper(7, 7), 1.0);
  // k = 0 is the closed form 1 - alpha^(1/n).
  EXPECT_NEAR(*clopper_pearson_upper(0, 20), 1.0 - std::pow(0.05, 1.0 / 20.0), 1e-15);
}

TEST(RecognitionMetrics, RefusesWrongInputs) {
  const ScoreMatrix m = small_matrix();
  // Sizes that disagree.
  ScoreMatrix short_values = m;
  short_values.values.pop_back();
  EXPECT_EQ(recognition_metrics(short_values, kProbes, kGallery).error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(recognition_metrics(m, std::vector<SubjectId>{kA, kB}, kGallery));
  EXPECT_FALSE(recognition_metrics(m, kProbes, std::vector<SubjectId>{kA, kB, kC}));
  // An empty gallery, no probes.
  EXPECT_EQ(recognition_metrics({5, 0, {}}, kProbes, {}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(verification_scores({0, 4, {}}, {}, kGallery));
  // No closed-set probe; no impostor pair.
  EXPECT_FALSE(recognition_metrics({1, 4, {0.1f, 0.2f, 0.3f, 0.4f}}, std::vector<SubjectId>{kE}, kGallery));
  EXPECT_FALSE(recognition_metrics({1, 1, {0.9f}}, std::vector<SubjectId>{kA}, std::vector<SubjectId>{kA}));
  // A NaN score; options out of range.
  ScoreMatrix nan = m;
  nan.values[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(recognition_metrics(nan, kProbes, kGallery));
  RecognitionOptions o;
  o.far = 1.5;
  EXPECT_FALSE(recognition_metrics(m, kProbes, kGallery, o));
  o = {};
  o.max_rank = 0;
  EXPECT_FALSE(recognition_metrics(m, kProbes, kGallery, o));
  o = {};
  o.roc_points_per_decade = 0;
  EXPECT_FALSE(recognition_metrics(m, kProbes, kGallery, o));
  // Unsorted or empty score sets.
  EXPECT_FALSE(operating_point({{0.9f, 0.1f}, {0.2f}}, 0.1));
  EXPECT_FALSE(operating_point({{0.9f}, {}}, 0.1));
  EXPECT_FALSE(equal_error_rate({{}, {0.2f}}));
  // Unlock.
  EXPECT_FALSE(choose_threshold({}, 0.001));
  EXPECT_FALSE(choose_threshold(std::vector<float>{0.1f}, -0.1));
  EXPECT_FALSE(apply_threshold({}, std::vector<float>{0.1f}, 0.5f));
  EXPECT_FALSE(apply_threshold(std::vector<float>{0.1f}, std::vector<float>{0.1f}, std::nanf("")));
  EXPECT_FALSE(clopper_pearson_upper(0, 0));
  EXPECT_FALSE(clopper_pearson_upper(3, 2));
  EXPECT_FALSE(clopper_pearson_upper(1, 10, 1.0));
}

TEST(RecognitionPlots, CmcRocAndHistogramRender) {
  const auto dir = testing::scratch_dir("eval");
  const Result<RecognitionResult> a = recognition_metrics(small_matrix(), kProbes, kGallery);
  ScoreMatrix better = small_matrix();
  better.values[4 * 1 + 1] = 0.95f;  // probe B now rank 1
  const Result<RecognitionResult> b = recognition_metrics(better, kProbes, kGallery);
  ASSERT_TRUE(a);
  ASSERT_TRUE(b);
  const std::vector<NamedRecognition> methods{{"method a", &*a}, {"method b", &*b}};

  const LineFigure cmc = cmc_figure("CMC (test)", methods);
  ASSERT_EQ(cmc.panels.size(), 1u);
  ASSERT_EQ(cmc.panels[0].series.size(), 2u);
  EXPECT_EQ(cmc.panels[0].series[0].points.front(), std::make_pair(1.0, 50.0));
  EXPECT_EQ(cmc.panels[0].series[1].points.front(), std::make_pair(1.0, 75.0));
  EXPECT_TRUE(write_png(dir / "cmc.png", cmc));

  const LineFigure roc = roc_figure("ROC (test)", methods);
  ASSERT_EQ(roc.panels.size(), 1u);
  EXPECT_EQ(roc.panels[0].x.max, 0.0);
  EXPECT_EQ(roc.panels[0].x.min, -2.0);  // the grid starts at 1/16, in the decade below 0.1
  EXPECT_EQ(roc.panels[0].series[0].points.back(), std::make_pair(0.0, 100.0));
  EXPECT_TRUE(write_png(dir / "roc.png", roc));

  const Result<VerificationScores> s = verification_scores(small_matrix(), kProbes, kGallery);
  ASSERT_TRUE(s);
  const LineFigure histogram = score_histogram_figure("Scores (test)", s->genuine, s->impostor, 0.62f);
  ASSERT_EQ(histogram.panels.size(), 2u);            // linear and log10 shares
  ASSERT_EQ(histogram.panels[0].series.size(), 3u);  // genuine, impostor, threshold
  ASSERT_EQ(histogram.panels[1].series.size(), 3u);
  // The log panel holds log10 of the linear panel's shares (empty bins on its floor).
  for (std::size_t i = 0; i < histogram.panels[0].series[1].points.size(); ++i) {
    const double share = histogram.panels[0].series[1].points[i].second;
    const double y = histogram.panels[1].series[1].points[i].second;
    if (share > 0.0) {
      EXPECT_NEAR(y, std::log10(share), 1e-12);
    }
    EXPECT_GE(y, histogram.panels[1].y.min);
  }
  PlotLayout layout;
  const Result<RgbImage> image = render(histogram, &layout);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_EQ(layout.legend_text.size(), 3u);
  EXPECT_TRUE(write_png(dir / "histogram.png", histogram));
  // Each histogram's bins add up to 100% of its set.
  for (int k = 0; k < 2; ++k) {
    const auto& points = histogram.panels[0].series[static_cast<std::size_t>(k)].points;
    double total = 0.0;
    for (std::size_t i = 1; i + 1 < points.size(); i += 2) total += points[i].second;
    EXPECT_NEAR(total, 100.0, 1e-9) << k;
  }
  // Without methods a figure does not render (plot.h's refusal).
  EXPECT_FALSE(render(cmc_figure("CMC (test)", {})));
}

}  // namespace
}  // namespace sparseface::eval
