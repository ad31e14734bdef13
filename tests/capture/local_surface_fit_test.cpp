// The refinement's local quadratic (capture/decode/local_surface_fit.h)
// against what it must do: reproduce an exact quadratic surface, predict with
// the variance it claims (Monte Carlo over the noise, tapered weights
// included), inflate it when the surface is not a quadratic, and refuse
// layouts it cannot fit.
#include "capture/decode/local_surface_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace sparseface {
namespace {

struct Neighbour {
  float du, dv;
};

// Dots of a jittered grid about 8 px apart within 18 px, the centre left out.
std::vector<Neighbour> neighbourhood(std::mt19937& rng) {
  std::uniform_real_distribution<float> jitter(-2.0f, 2.0f);
  std::vector<Neighbour> n;
  for (int j = -2; j <= 2; ++j) {
    for (int i = -2; i <= 2; ++i) {
      if (i == 0 && j == 0) continue;
      n.push_back({8.0f * i + jitter(rng), 8.0f * j + jitter(rng)});
    }
  }
  return n;
}

float taper(const Neighbour& n) { return 1.0f / (1.0f + (n.du * n.du + n.dv * n.dv) / 36.0f); }

// A smooth surface of disparity offsets (px) at (du, dv) px.
float quadratic(float du, float dv) { return 0.3f + 0.02f * du - 0.01f * dv + 4e-4f * du * du - 2e-4f * du * dv + 3e-4f * dv * dv; }

TEST(LocalSurfaceFit, ReproducesAnExactQuadratic) {
  std::mt19937 rng(1);
  const auto n = neighbourhood(rng);
  LocalSurfaceFit fit(6.0f);
  for (const Neighbour& k : n) fit.add(k.du, k.dv, quadratic(k.du, k.dv), 0.01f, taper(k));
  const auto p = fit.predict();
  ASSERT_TRUE(p.ok);
  EXPECT_NEAR(p.value, quadratic(0, 0), 1e-4f);
  EXPECT_GT(p.variance, 0.0f);
  EXPECT_LT(p.variance, 0.01f);  // better than one neighbour alone
}

TEST(LocalSurfaceFit, ClaimedVarianceMatchesTheScatterOfItsPredictions) {
  std::mt19937 rng(2);
  const auto n = neighbourhood(rng);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  const float sigma = 0.1f;  // px, every neighbour
  double sum = 0, sum2 = 0, claimed = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    LocalSurfaceFit fit(6.0f);
    for (const Neighbour& k : n) fit.add(k.du, k.dv, quadratic(k.du, k.dv) + sigma * noise(rng), sigma * sigma, taper(k));
    const auto p = fit.predict();
    ASSERT_TRUE(p.ok);
    const double e = static_cast<double>(p.value) - static_cast<double>(quadratic(0, 0));
    sum += e;
    sum2 += e * e;
    claimed += static_cast<double>(p.variance);
  }
  const double mean = sum / trials, var = sum2 / trials - mean * mean;
  EXPECT_NEAR(mean, 0.0, 4.0 * std::sqrt(var / trials));  // unbiased
  // The sandwich is exact for pure noise; the chi^2 inflation (max(1, chi^2 / E))
  // adds on average ~20-40% at this many neighbours, never removes.
  EXPECT_GT(claimed / trials, 0.95 * var);
  EXPECT_LT(claimed / trials, 1.6 * var);
}

TEST(LocalSurfaceFit, InflatesItsVarianceWhenTheSurfaceIsNotAQuadratic) {
  std::mt19937 rng(3);
  const auto n = neighbourhood(rng);
  LocalSurfaceFit smooth(6.0f), rough(6.0f);
  for (const Neighbour& k : n) {
    smooth.add(k.du, k.dv, quadratic(k.du, k.dv), 0.01f, taper(k));
    // A step of 1 px across the neighbourhood: far outside the claimed 0.1 px noise.
    rough.add(k.du, k.dv, quadratic(k.du, k.dv) + (k.du > 0 ? 1.0f : 0.0f), 0.01f, taper(k));
  }
  const auto a = smooth.predict(), b = rough.predict();
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_GT(b.variance, 5.0f * a.variance);
}

TEST(LocalSurfaceFit, RefusesTooFewNeighboursAndDegenerateLayouts) {
  LocalSurfaceFit few(6.0f);
  for (int i = 0; i < LocalSurfaceFit::kTerms + 1; ++i) few.add(static_cast<float>(i), static_cast<float>(i * i % 5), 0.0f, 0.01f, 1.0f);
  EXPECT_FALSE(few.predict().ok);  // needs kTerms + 2
  LocalSurfaceFit line(6.0f);
  for (int i = -6; i <= 6; ++i) line.add(static_cast<float>(i), 0.0f, 0.1f * i, 0.01f, 1.0f);  // all on v = 0
  EXPECT_FALSE(line.predict().ok);
}

}  // namespace
}  // namespace sparseface
