// A weighted least-squares quadratic d(x, y) = p0 + p1 x + p2 y + p3 x^2 +
// p4 x y + p5 y^2 through a dot's decoded neighbours, for the decoder's
// refinement (speckle_decoder.h, step 5): its value at the dot (p0) predicts
// the dot's disparity from the neighbours alone.
//
// Why a quadratic and not a plane: a face curves by a few pixels of
// disparity over the 20-40 px neighbourhood a far dot needs to find enough
// neighbours, and a plane's prediction at the centre is biased by that
// curvature (a nose tip sits above the plane through the cheeks around it).
// The bias is systematic, so no variance estimate from the residuals covers
// it: with a plane at radius 6 px, 1.3% of the decoded points at 500 mm were
// more than 5 mm off. A quadratic is unbiased to second order; its intercept
// is noisier than a plane's, and the variance says so.
//
// Coordinates are offsets from the dot in units of `scale` px (about the
// neighbourhood's radius, so that the normal matrix is well conditioned);
// values are offsets from the dot's own disparity. Everything is on the stack
// (up to kMaxNeighbours neighbours).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace sparseface {

class LocalSurfaceFit {
 public:
  static constexpr int kTerms = 6;

  struct Prediction {
    bool ok = false;
    float value = 0.0f;     // p0: the prediction at the dot
    float variance = 0.0f;  // of the neighbours' prediction d_i + p0 (the sandwich), inflated by the misfit
  };

  explicit LocalSurfaceFit(float scale_px) : inv_scale_(1.0f / scale_px) {}

  static constexpr std::uint32_t kMaxNeighbours = 128;  // more are left out (3 x 3 tiles hold ~30, 5 x 5 ~85)

  // One neighbour at offset (du, dv) px with value offset dd, its variance
  // and a taper in (0, 1] (its weight is taper / variance).
  [[gnu::always_inline]] void add(float du, float dv, float dd, float variance, float taper) {
    if (count_ == kMaxNeighbours) return;
    const float w = taper / variance;
    const float x = du * inv_scale_, y = dv * inv_scale_;
    x_[count_] = x;
    y_[count_] = y;
    w2var_[count_] = w * taper;  // w^2 variance
    taper_sum_ += taper;
    // The 21 products (w phi_r) phi_c, c >= r, in normal_'s order, as three
    // 8-lane vectors of shuffled copies (the padding lanes multiply zeros):
    // each lane rounds exactly as a loop over r and c would.
    const Lanes phi = {1.0f, x, y, x * x, x * y, y * y, 0.0f, 0.0f};
    const Lanes wphi = w * phi;
    constexpr Index r0 = {0, 0, 0, 0, 0, 0, 1, 1}, c0 = {0, 1, 2, 3, 4, 5, 1, 2};
    constexpr Index r1 = {1, 1, 1, 2, 2, 2, 2, 3}, c1 = {3, 4, 5, 2, 3, 4, 5, 3};
    constexpr Index r2 = {3, 3, 4, 4, 5, 6, 6, 6}, c2 = {4, 5, 4, 5, 5, 6, 6, 6};
    normal_[0] += __builtin_shuffle(wphi, r0) * __builtin_shuffle(phi, c0);
    normal_[1] += __builtin_shuffle(wphi, r1) * __builtin_shuffle(phi, c1);
    normal_[2] += __builtin_shuffle(wphi, r2) * __builtin_shuffle(phi, c2);
    rhs_ += wphi * dd;
    sdd_ += w * dd * dd;
    ++count_;
  }

  std::uint32_t count() const { return count_; }

  // Needs at least kTerms + 2 neighbours (a residual with two degrees of
  // freedom) and a positive definite normal matrix (neighbours not all on a
  // line or conic).
  [[gnu::always_inline]] Prediction predict() const {
    Prediction p;
    if (count_ < kTerms + 2) return p;
    // Cholesky in double: the quadratic terms make the matrix's entries span
    // several orders of magnitude.
    double l[kTerms][kTerms] = {};
    int k = 0;
    double a[kTerms][kTerms];
    const auto normal = [this](int index) { return static_cast<double>(normal_[index / 8][index % 8]); };
    for (int r = 0; r < kTerms; ++r) {
      for (int c = r; c < kTerms; ++c) a[r][c] = a[c][r] = normal(k++);
    }
    for (int j = 0; j < kTerms; ++j) {
      double d = a[j][j];
      for (int m = 0; m < j; ++m) d -= l[j][m] * l[j][m];
      // Relative to the diagonal, above the float accumulation's rounding (~1e-7).
      if (!(d > 1e-6 * a[j][j]) || !(d > 0.0)) return p;
      l[j][j] = std::sqrt(d);
      for (int i = j + 1; i < kTerms; ++i) {
        double s = a[i][j];
        for (int m = 0; m < j; ++m) s -= l[i][m] * l[j][m];
        l[i][j] = s / l[j][j];
      }
    }
    // params = N^-1 rhs and z = N^-1 e0 (p0 = z . rhs = sum_k w_k (phi_k . z) dd_k).
    std::array<double, kTerms> params, z;
    solve_both(l, rhs_, params, z);
    // sum_k w_k (phi_k . z) = (N z)_0 = 1, so d_i + p0 = sum_k w_k (phi_k . z) d_k:
    // the dot's own value cancels, and the prediction's variance is sum_k
    // w_k^2 var_k (phi_k . z)^2 (the sandwich), not z[0] = (N^-1)_00, which is
    // right only for untapered inverse-variance weights and overstates it by
    // up to ~2x here.
    double variance = 0.0;
    for (std::uint32_t q = 0; q < count_; ++q) {
      const double x = x_[q], y = y_[q];
      const double g = z[0] + x * z[1] + y * z[2] + x * x * z[3] + x * y * z[4] + y * y * z[5];
      variance += static_cast<double>(w2var_[q]) * g * g;
    }
    // Misfit: chi^2 over its expectation under the model, sum_k taper_k (1 -
    // leverage_k), with the mean leverage kTerms / count for each.
    double chi2 = static_cast<double>(sdd_);
    for (int r = 0; r < kTerms; ++r) chi2 -= params[r] * static_cast<double>(rhs_[r]);
    const double expected = static_cast<double>(taper_sum_) * static_cast<double>(count_ - kTerms) / count_;
    const double inflate = std::max(1.0, chi2 / expected);
    p.ok = variance > 0.0;
    p.value = static_cast<float>(params[0]);
    p.variance = static_cast<float>(variance * inflate);
    return p;
  }

 private:
  using Lanes = float __attribute__((vector_size(32)));
  using Index = std::int32_t __attribute__((vector_size(32)));

  // L L^T x = b by forward and back substitution, for b = rhs (into params)
  // and b = e0 (into z) side by side: two independent chains of divisions
  // in flight instead of one after the other.
  static void solve_both(const double (&l)[kTerms][kTerms], const Lanes& rhs, std::array<double, kTerms>& params,
                         std::array<double, kTerms>& z) {
    for (int i = 0; i < kTerms; ++i) {
      double s = static_cast<double>(rhs[i]), t = i == 0 ? 1.0 : 0.0;
      for (int m = 0; m < i; ++m) {
        s -= l[i][m] * params[m];
        t -= l[i][m] * z[m];
      }
      params[i] = s / l[i][i];
      z[i] = t / l[i][i];
    }
    for (int i = kTerms - 1; i >= 0; --i) {
      double s = params[i], t = z[i];
      for (int m = i + 1; m < kTerms; ++m) {
        s -= l[m][i] * params[m];
        t -= l[m][i] * z[m];
      }
      params[i] = s / l[i][i];
      z[i] = t / l[i][i];
    }
  }

  float inv_scale_;
  Lanes normal_[3] = {};  // upper triangle, row-major: 21 of 24 lanes
  Lanes rhs_ = {};        // 6 of 8 lanes
  float sdd_ = 0.0f;
  float taper_sum_ = 0.0f;
  std::uint32_t count_ = 0;
  std::array<float, kMaxNeighbours> x_, y_, w2var_;  // for the variance (predict())
};

}  // namespace sparseface
