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
// it (a plane's outliers at 500 mm: bench/README.md, "Accuracy, the sensor
// protocol"). A quadratic is unbiased to second order; its intercept is
// noisier than a plane's, and the variance says so.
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

  // More are left out: the decoder's 3 x 3 and 5 x 5 tiles hold far fewer
  // (BM_LocalSurfaceFit in bench/capture_bench.cpp times their usual counts).
  static constexpr std::uint32_t kMaxNeighbours = 128;

  // One neighbour at offset (du, dv) px with value offset dd, the inverse of
  // its variance (the caller has it per dot: one division per dot, not per
  // use) and a taper in (0, 1] (its weight is taper / variance). Only
  // stored: predict() sums eight neighbours at a time.
  [[gnu::always_inline]] void add(float du, float dv, float dd, float inverse_variance, float taper) {
    if (count_ == kMaxNeighbours) return;
    x_[count_] = du * inv_scale_;
    y_[count_] = dv * inv_scale_;
    d_[count_] = dd;
    w_[count_] = taper * inverse_variance;
    taper_[count_] = taper;
    ++count_;
  }

  // Needs at least kTerms + 2 neighbours (a residual with two degrees of
  // freedom) and a positive definite normal matrix (neighbours not all on a
  // line or conic).
  [[gnu::always_inline]] Prediction predict() const {
    Prediction p;
    if (count_ < kTerms + 2) return p;
    // N = L L^T (Cholesky) in double: the quadratic terms make the matrix's
    // entries span several orders of magnitude. The diagonal's reciprocals
    // are taken once, so that the substitutions below multiply: a division
    // in each of their steps had been the longest chain of the refinement.
    const Sums sums = sum_neighbours();
    // The matrices' entries read from the moments (the loops unroll, so the
    // table's look-ups are constants); no 6 x 6 copies on the stack.
    const auto a = [&sums](int r, int c) { return static_cast<double>(sums.normal[kMonomialOf[r][c]]); };
    const auto spread = [&sums](int r, int c) { return static_cast<double>(sums.spread[kMonomialOf[r][c]]); };
    double l[kTerms][kTerms];  // lower triangle only
    double inv_diag[kTerms];
#pragma GCC unroll 6
    for (int j = 0; j < kTerms; ++j) {
      double d = a(j, j);
#pragma GCC unroll 6
      for (int m = 0; m < j; ++m) d -= l[j][m] * l[j][m];
      // Relative to the diagonal, above the float accumulation's rounding (~1e-7).
      if (!(d > 1e-6 * a(j, j)) || !(d > 0.0)) return p;
      l[j][j] = std::sqrt(d);
      inv_diag[j] = 1.0 / l[j][j];
#pragma GCC unroll 6
      for (int i = j + 1; i < kTerms; ++i) {
        double s = a(i, j);
#pragma GCC unroll 6
        for (int m = 0; m < j; ++m) s -= l[i][m] * l[j][m];
        l[i][j] = s * inv_diag[j];
      }
    }
    // Forward substitution only, for b = L^-1 rhs and e = L^-1 e0 side by
    // side: the intercept p0 = e0^T N^-1 rhs = e . b, and the misfit's
    // params . rhs = rhs^T N^-1 rhs = b . b.
    double b[kTerms], e[kTerms];
#pragma GCC unroll 6
    for (int i = 0; i < kTerms; ++i) {
      double s = static_cast<double>(sums.rhs[i]), t = i == 0 ? 1.0 : 0.0;
#pragma GCC unroll 6
      for (int m = 0; m < i; ++m) {
        s -= l[i][m] * b[m];
        t -= l[i][m] * e[m];
      }
      b[i] = s * inv_diag[i];
      e[i] = t * inv_diag[i];
    }
    // z = N^-1 e0 = L^-T e: the intercept is sum_k w_k (phi_k . z) dd_k, and
    // sum_k w_k (phi_k . z) = (N z)_0 = 1, so d_i + p0 = sum_k w_k (phi_k .
    // z) d_k: the dot's own value cancels, and the prediction's variance is
    // sum_k w_k^2 var_k (phi_k . z)^2 = z^T S z (the sandwich, S the spread
    // matrix), not z[0] = (N^-1)_00, which is right only for untapered
    // inverse-variance weights and overstates it with the taper.
    double z[kTerms];
#pragma GCC unroll 6
    for (int i = kTerms - 1; i >= 0; --i) {
      double t = e[i];
#pragma GCC unroll 6
      for (int m = i + 1; m < kTerms; ++m) t -= l[m][i] * z[m];
      z[i] = t * inv_diag[i];
    }
    double variance = 0.0;
#pragma GCC unroll 6
    for (int r = 0; r < kTerms; ++r) {
      double row = 0.5 * spread(r, r) * z[r];  // S is symmetric: the upper triangle twice
#pragma GCC unroll 6
      for (int c = r + 1; c < kTerms; ++c) row += spread(r, c) * z[c];
      variance += z[r] * row;
    }
    variance *= 2.0;
    // Misfit: chi^2 over its expectation under the model, sum_k taper_k (1 -
    // leverage_k), with the mean leverage kTerms / count for each.
    double intercept = 0.0, explained = 0.0;
#pragma GCC unroll 6
    for (int i = 0; i < kTerms; ++i) {
      intercept += e[i] * b[i];
      explained += b[i] * b[i];
    }
    const double chi2 = static_cast<double>(sums.sdd) - explained;
    const double expected = static_cast<double>(sums.taper) * static_cast<double>(count_ - kTerms) / count_;
    const double inflate = std::max(1.0, chi2 / expected);
    p.ok = variance > 0.0;
    p.value = static_cast<float>(intercept);
    p.variance = static_cast<float>(variance * inflate);
    return p;
  }

 private:
  using Lanes = float __attribute__((vector_size(32)));
  using Index = std::int32_t __attribute__((vector_size(32)));
  using Half = float __attribute__((vector_size(16)));

  // phi = (1, x, y, x^2, xy, y^2), so N_rc = sum_k w_k phi_r phi_c takes only
  // the 15 moments sum_k w_k x^a y^b, a + b <= 4, in this order:
  // 1, x, y, x^2, xy, y^2, x^3, x^2y, xy^2, y^3, x^4, x^3y, x^2y^2, xy^3, y^4.
  static constexpr int kMoments = 15;
  static constexpr std::uint8_t kMonomialOf[kTerms][kTerms] = {{0, 1, 2, 3, 4, 5},    {1, 3, 4, 6, 7, 8},
                                                               {2, 4, 5, 7, 8, 9},    {3, 6, 7, 10, 11, 12},
                                                               {4, 7, 8, 11, 12, 13}, {5, 8, 9, 12, 13, 14}};

  struct Sums {
    float normal[kMoments];  // sum_k w_k m(x_k, y_k)
    float spread[kMoments];  // sum_k w_k^2 var_k m(x_k, y_k) = sum_k w_k taper_k m(...)
    float rhs[kTerms];       // sum_k w_k phi_k dd_k
    float sdd, taper;        // sum_k w_k dd_k^2, sum_k taper_k
  };

  // By reference: a 32-byte vector passed by value changes the ABI where AVX is off (-Wpsabi; the debug build
  // does not inline).
  [[gnu::always_inline]] static float horizontal_sum(const Lanes& v) {
    const Half h = __builtin_shufflevector(v, v, 0, 1, 2, 3) + __builtin_shufflevector(v, v, 4, 5, 6, 7);
    return (h[0] + h[2]) + (h[1] + h[3]);
  }

  // The sums over the neighbours, eight a step, one per lane (the last step's
  // lanes past count_ masked to zero weight): plain vector products, no
  // shuffles, where a neighbour at a time had to build its products' lanes.
  [[gnu::always_inline]] Sums sum_neighbours() const {
    Lanes normal[kMoments] = {}, spread[kMoments] = {}, rhs[kTerms] = {}, sdd = {}, taper_sum = {};
    const Index lane = {0, 1, 2, 3, 4, 5, 6, 7};
    for (std::uint32_t q = 0; q < count_; q += 8) {
      const Index live = lane < static_cast<std::int32_t>(count_ - q);  // all ones, or zero past the end
      // Every input masked: a lane past the end holds whatever was there, a NaN perhaps, and 0 * NaN is no zero.
      Lanes x, y, d, w, t;
      const auto load = [&](const std::array<float, kMaxNeighbours>& from, Lanes& v) {
        __builtin_memcpy(&v, from.data() + q, sizeof v);
        v = reinterpret_cast<Lanes>(reinterpret_cast<Index>(v) & live);
      };
      load(x_, x);
      load(y_, y);
      load(d_, d);
      load(w_, w);
      load(taper_, t);
      const Lanes x2 = x * x, xy = x * y, y2 = y * y;
      const Lanes m[kMoments] = {Lanes{} + 1.0f, x,      y,       x2,      xy,      y2,      x2 * x, x2 * y,
                                 x * y2,         y2 * y, x2 * x2, x2 * xy, x2 * y2, xy * y2, y2 * y2};
      const Lanes wt = w * t, wd = w * d;
      for (int k = 0; k < kMoments; ++k) {
        normal[k] += w * m[k];
        spread[k] += wt * m[k];
      }
      for (int k = 0; k < kTerms; ++k) rhs[k] += wd * m[k];
      sdd += wd * d;
      taper_sum += t;
    }
    Sums s;
    for (int k = 0; k < kMoments; ++k) {
      s.normal[k] = horizontal_sum(normal[k]);
      s.spread[k] = horizontal_sum(spread[k]);
    }
    for (int k = 0; k < kTerms; ++k) s.rhs[k] = horizontal_sum(rhs[k]);
    s.sdd = horizontal_sum(sdd);
    s.taper = horizontal_sum(taper_sum);
    return s;
  }

  float inv_scale_;
  std::uint32_t count_ = 0;
  // The neighbours, x and y in units of the scale; padded to whole 8-lane
  // steps (lanes past count_ are read and masked, never used).
  alignas(32) std::array<float, kMaxNeighbours> x_, y_, d_, w_, taper_;
};

}  // namespace sparseface
