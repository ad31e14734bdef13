// The refinement's local quadratic (capture/decode/local_surface_fit.h)
// against what it must do: reproduce an exact quadratic surface, predict with
// the variance it claims (Monte Carlo over the noise, tapered weights
// included), inflate it when the surface is not a quadratic, and refuse
// layouts it cannot fit.
#include "capture/decode/local_surface_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
float quadratic(float du, float dv) {
  return 0.3f + 0.02f * du - 0.01f * dv + 4e-4f * du * du - 2e-4f * du * dv + 3e-4f * dv * dv;
}

TEST(LocalSurfaceFit, ReproducesAnExactQuadratic) {
  std::mt19937 rng(1);
  const auto n = neighbourhood(rng);
  LocalSurfaceFit fit(6.0f);
  for (const Neighbour& k : n) fit.add(k.du, k.dv, quadratic(k.du, k.dv), 100.0f, taper(k));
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
    for (const Neighbour& k : n)
      fit.add(k.du, k.dv, quadratic(k.du, k.dv) + sigma * noise(rng), 1.0f / (sigma * sigma), taper(k));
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
  // only adds (by how much: bench/README.md, "Margins of the tests").
  EXPECT_GT(claimed / trials, 0.95 * var);
  EXPECT_LT(claimed / trials, 1.6 * var);
}

TEST(LocalSurfaceFit, InflatesItsVarianceWhenTheSurfaceIsNotAQuadratic) {
  std::mt19937 rng(3);
  const auto n = neighbourhood(rng);
  LocalSurfaceFit smooth(6.0f), rough(6.0f);
  for (const Neighbour& k : n) {
    smooth.add(k.du, k.dv, quadratic(k.du, k.dv), 100.0f, taper(k));
    // A step of 1 px across the neighbourhood: far outside the claimed 0.1 px noise.
    rough.add(k.du, k.dv, quadratic(k.du, k.dv) + (k.du > 0 ? 1.0f : 0.0f), 100.0f, taper(k));
  }
  const auto a = smooth.predict(), b = rough.predict();
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_GT(b.variance, 5.0f * a.variance);
}

// The textbook computation beside the fast one: the 6 x 6 normal matrix
// built neighbour by neighbour in double, solved by Gauss-Jordan, the
// sandwich variance summed over the neighbours, the chi^2 inflation as
// documented. LocalSurfaceFit sums moments eight lanes at a time in float.
LocalSurfaceFit::Prediction reference_fit(const std::vector<double>& du, const std::vector<double>& dv,
                                          const std::vector<double>& dd, const std::vector<double>& inv_var,
                                          const std::vector<double>& taper, double scale) {
  constexpr int n = LocalSurfaceFit::kTerms;
  double a[n][n + 1] = {}, sdd = 0, taper_sum = 0;
  const auto phi = [](double x, double y, double(&out)[n]) {
    const double v[n] = {1, x, y, x * x, x * y, y * y};
    for (int r = 0; r < n; ++r) out[r] = v[r];
  };
  for (std::size_t k = 0; k < du.size(); ++k) {
    double f[n];
    phi(du[k] / scale, dv[k] / scale, f);
    const double w = taper[k] * inv_var[k];
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) a[r][c] += w * f[r] * f[c];
      a[r][n] += w * f[r] * dd[k];
    }
    sdd += w * dd[k] * dd[k];
    taper_sum += taper[k];
  }
  double inv[n][2 * n] = {};  // [N | I] -> [I | N^-1]
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) inv[r][c] = a[r][c];
    inv[r][n + r] = 1.0;
  }
  for (int c = 0; c < n; ++c) {
    int pivot = c;
    for (int r = c + 1; r < n; ++r) pivot = std::fabs(inv[r][c]) > std::fabs(inv[pivot][c]) ? r : pivot;
    for (int k = 0; k < 2 * n; ++k) std::swap(inv[c][k], inv[pivot][k]);
    const double d = inv[c][c];
    for (int k = 0; k < 2 * n; ++k) inv[c][k] /= d;
    for (int r = 0; r < n; ++r) {
      if (r == c) continue;
      const double m = inv[r][c];
      for (int k = 0; k < 2 * n; ++k) inv[r][k] -= m * inv[c][k];
    }
  }
  double params[n] = {}, z[n];
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) params[r] += inv[r][n + c] * a[c][n];
    z[r] = inv[r][n];  // N^-1 e0
  }
  double variance = 0, chi2 = sdd;
  for (std::size_t k = 0; k < du.size(); ++k) {
    double f[n];
    phi(du[k] / scale, dv[k] / scale, f);
    double g = 0;
    for (int r = 0; r < n; ++r) g += f[r] * z[r];
    const double w = taper[k] * inv_var[k];
    variance += w * w / inv_var[k] * g * g;
  }
  for (int r = 0; r < n; ++r) chi2 -= params[r] * a[r][n];
  const auto count = static_cast<double>(du.size());
  const double inflate = std::max(1.0, chi2 / (taper_sum * (count - n) / count));
  return {true, static_cast<float>(params[0]), static_cast<float>(variance * inflate)};
}

TEST(LocalSurfaceFit, AgreesWithTheTextbookFitAtEveryNeighbourCount) {
  // Every count from the least it accepts to past its capacity (the steps
  // of eight lanes and their masked tails), a noisy curved surface.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> offset(-20.0f, 20.0f), sigma(0.05f, 0.3f), unit(-1.0f, 1.0f);
  for (std::uint32_t count = LocalSurfaceFit::kTerms + 2; count <= LocalSurfaceFit::kMaxNeighbours + 3; ++count) {
    std::vector<double> du, dv, dd, inv_var, tapers;
    LocalSurfaceFit fit(6.0f);
    for (std::uint32_t k = 0; k < count; ++k) {
      const Neighbour n{offset(rng), offset(rng)};
      const float s = sigma(rng);
      const float value = quadratic(n.du, n.dv) + s * unit(rng) + (k % 7 == 0 ? 0.5f : 0.0f);  // some misfit
      fit.add(n.du, n.dv, value, 1.0f / (s * s), taper(n));
      if (k < LocalSurfaceFit::kMaxNeighbours) {  // the fit leaves out what is past its capacity
        du.push_back(static_cast<double>(n.du));
        dv.push_back(static_cast<double>(n.dv));
        dd.push_back(static_cast<double>(value));
        inv_var.push_back(static_cast<double>(1.0f / (s * s)));
        tapers.push_back(static_cast<double>(taper(n)));
      }
    }
    const auto got = fit.predict();
    const auto want = reference_fit(du, dv, dd, inv_var, tapers, 6.0);
    ASSERT_TRUE(got.ok) << count;
    // Float sums of ~100 terms against double: relative 1e-4 of the variance, and of the scale of the values.
    EXPECT_NEAR(got.value, want.value, 1e-3f + 1e-2f * std::sqrt(want.variance)) << count;
    EXPECT_NEAR(got.variance, want.variance, 1e-3f * want.variance) << count;
    EXPECT_GT(want.variance, 0.0f);
  }
}

TEST(LocalSurfaceFit, RefusesTooFewNeighboursAndDegenerateLayouts) {
  LocalSurfaceFit few(6.0f);
  for (int i = 0; i < LocalSurfaceFit::kTerms + 1; ++i)
    few.add(static_cast<float>(i), static_cast<float>(i * i % 5), 0.0f, 100.0f, 1.0f);
  EXPECT_FALSE(few.predict().ok);  // needs kTerms + 2
  LocalSurfaceFit line(6.0f);
  for (int i = -6; i <= 6; ++i) line.add(static_cast<float>(i), 0.0f, 0.1f * i, 100.0f, 1.0f);  // all on v = 0
  EXPECT_FALSE(line.predict().ok);
}

}  // namespace
}  // namespace sparseface
