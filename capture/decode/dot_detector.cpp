#include "capture/decode/dot_detector.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "common/target_clones.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sparseface {
namespace {

constexpr std::uint32_t kCell = 4;    // background cells (minima)
constexpr std::uint32_t kBlock = 16;  // background blocks (thresholds, fine background)
constexpr std::uint32_t kCellsPerBlock = kBlock / kCell;
// Mean of the minimum of 16 standard normal samples: the bias of a cell minimum.
constexpr float kMinOf16Bias = 1.766f;
constexpr float kClipSigma = 2.5f;
constexpr std::uint32_t kChunk = 64;  // early-rejection granularity of the local-maximum test, px
// Slack of the width gate: 2.5 sigmas of a 3-pixel profile difference (~2.2 pixel sigmas).
constexpr float kRatioSlackSigma = 5.5f;

// exp(a) for |a| <= 1.2: Taylor to a^8 (relative error < 3e-7 at 1.2;
// the weights need far less), branch-free, no libm call; T is float or a
// vector of floats.
template <typename T>
[[gnu::always_inline]] inline T exp_small(T a) {
  T r = T{} + 1.0f / 40320.0f;
  r = r * a + 1.0f / 5040.0f;
  r = r * a + 1.0f / 720.0f;
  r = r * a + 1.0f / 120.0f;
  r = r * a + 1.0f / 24.0f;
  r = r * a + 1.0f / 6.0f;
  r = r * a + 0.5f;
  r = r * a + 1.0f;
  return r * a + 1.0f;
}

// Vectors of 16 int16 lanes. Every helper that takes or returns one is
// always inlined: detect_pixels is built twice (x86-64-v3 and the baseline)
// and a 256-bit vector passed by value between the AVX clone and a
// baseline-ABI function (as an unoptimised build would call them) is
// returned in different places by each: -Wpsabi's warning, a crash at -O0.
using Peaks = std::int16_t __attribute__((vector_size(32)));

[[gnu::always_inline]] inline Peaks load16(const std::int16_t* p) {
  Peaks v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

[[gnu::always_inline]] inline Peaks min16(Peaks a, Peaks b) { return a < b ? a : b; }

// Lane permutations within each group of four: (1, 0, 3, 2), then (2, 3, 0, 1).
constexpr Peaks kSwapPairs = {1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14};
constexpr Peaks kSwapHalves = {2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13};

// Bit l set where lane l is all ones: SSE2's byte mask on x86-64 (in both
// clones' baseline), a loop elsewhere.
[[gnu::always_inline]] inline std::uint32_t lane_bits(Peaks v) {
#if defined(__SSE2__)
  __m128i lo, hi;
  std::memcpy(&lo, &v, sizeof lo);
  std::memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
  return static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_packs_epi16(lo, hi)));
#else
  std::uint32_t bits = 0;
  for (int l = 0; l < 16; ++l) bits |= static_cast<std::uint32_t>(v[l] != 0) << l;
  return bits;
#endif
}

// The 3 x 3 local-maximum test at a pixel of a row (up and dn: the rows
// above and below, at the same column): true where the pixel exceeds its
// threshold, is strictly above its neighbours before it in scan order and at
// least the ones after (a plateau gives one peak). T is std::int16_t (one
// pixel; `load` dereferences) or Peaks (16 pixels; load16): the one
// definition for both paths.
template <typename T, typename Load>
[[gnu::always_inline]] inline auto local_maxima(const std::int16_t* row, const std::int16_t* up, const std::int16_t* dn,
                                                const std::int16_t* thr, Load load) {
  const auto max = [](T a, T b) __attribute__((always_inline)) { return a > b ? a : b; };
  const T p = load(row);
  const T before = max(max(load(up - 1), load(up)), max(load(up + 1), load(row - 1)));
  const T after = max(max(load(row + 1), load(dn - 1)), max(load(dn), load(dn + 1)));
  return (p > load(thr)) & (p > before) & (p >= after);
}

// Whether any of pixels [x0, x1) exceeds its threshold. A full 64-pixel chunk
// is compared in four 16-lane vectors whose masks are OR-ed (no per-pixel
// store or branch); a partial chunk (the frame's right edge) one by one.
[[gnu::always_inline]] inline bool any_above(const std::int16_t* row, const std::int16_t* thr, std::uint32_t x0,
                                             std::uint32_t x1) {
  if (x1 - x0 != kChunk) {
    bool any = false;
    for (std::uint32_t x = x0; x < x1; ++x) any |= row[x] > thr[x];
    return any;
  }
  Peaks hits{};
  for (std::uint32_t part = 0; part < kChunk; part += 16) hits |= load16(row + x0 + part) > load16(thr + x0 + part);
  return lane_bits(hits) != 0;
}

// Integral of a unit Gaussian of width sigma centred at t over pixel [d - 0.5, d + 0.5].
double pixel_integral(double d, double t, double sigma) {
  const double s = 1.0 / (sigma * std::sqrt(2.0));
  return 0.5 * (std::erf((d + 0.5 - t) * s) - std::erf((d - 0.5 - t) * s));
}

}  // namespace

DotDetector::DotDetector(const SensorConfig& config, const DotDetectorOptions& options)
    : config_(config), options_(options) {
  // The centroid: a start t0 from the log-parabola of the 3-pixel profiles,
  // then one step of the Gaussian-weighted centroid over 5 pixels with the
  // spot's own width (the weighted centroid's fixed point is the matched
  // filter, the maximum-likelihood centre for background-limited noise);
  // for two Gaussians of equal width the step moves halfway, so it is
  // over-relaxed by relax = 2. What remains (pixel integration, the 5-pixel
  // window) is a smooth bias, removed by a table built here from the
  // noise-free forward model of exactly this procedure (1D: the profiles of
  // a separable spot are exact 1D profiles).
  const double sigma = config.photometry.spot_sigma_px > 0.05 ? config.photometry.spot_sigma_px : 0.9;
  const double sigma_w = std::sqrt(sigma * sigma + 1.0 / 12.0);
  relax_ = 2.0f;
  inv_sw2_ = static_cast<float>(1.0 / (sigma_w * sigma_w));
  k1_ = static_cast<float>(std::exp(-1.0 / (2.0 * sigma_w * sigma_w)));
  k2_ = static_cast<float>(std::exp(-4.0 / (2.0 * sigma_w * sigma_w)));
  const auto procedure = [&](double t) {
    const double a = pixel_integral(-1.0, t, sigma), b = pixel_integral(0.0, t, sigma),
                 c = pixel_integral(1.0, t, sigma);
    const double t0 = (c - a) / (a + b + c);
    double n = 0.0, m = 0.0;
    for (int k = -2; k <= 2; ++k) {
      const double wk = std::exp(-(k - t0) * (k - t0) / (2.0 * sigma_w * sigma_w));
      n += pixel_integral(k, t, sigma) * wk;
      m += pixel_integral(k, t, sigma) * wk * k;
    }
    return static_cast<double>(relax_) * (m / n - t0) + t0;
  };
  // Width gate from the options' sigma range: the ratio of the centre
  // profile pixel to its two neighbours for a centred spot of that width.
  const auto centre_ratio = [](double s) {
    return pixel_integral(0.0, 0.0, s) / (pixel_integral(-1.0, 0.0, s) + pixel_integral(1.0, 0.0, s));
  };
  min_ratio_ = static_cast<float>(centre_ratio(options_.max_spot_sigma_px));
  max_ratio_ = static_cast<float>(centre_ratio(options_.min_spot_sigma_px));
  for (int i = 0; i < kLutSize; ++i) {
    const double raw = static_cast<double>(kLutRange) * (2.0 * i / (kLutSize - 1) - 1.0);
    double lo = -1.2, hi = 1.2;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (procedure(mid) < raw ? lo : hi) = mid;
    }
    offset_lut_[static_cast<std::size_t>(i)] = static_cast<float>(0.5 * (lo + hi));
  }

  const std::size_t max_w = kIrFrameMaxWidth, max_h = kIrFrameMaxHeight;
  const std::size_t blocks = ((max_w + kBlock - 1) / kBlock) * ((max_h + kBlock - 1) / kBlock);
  row_min_.assign(max_w + kCell, 0);
  block_sum_.assign((max_w + kBlock - 1) / kBlock, 0);
  threshold_.assign(blocks, 0);
  clip_.assign(blocks, 0);
  coarse_bg_.assign(blocks, 0.0f);
  background_.assign(blocks, 0.0f);
  sigma_.assign(blocks, 1.0f);
  thr_px_.assign(max_w, 0);
  clip_px_.assign(max_w, 0);
  col_sum_.assign(max_w, 0);
  col_count_.assign(max_w, 0);
  candidates_.assign(std::max<std::size_t>(options_.max_candidates, 1), 0);
}

inline float DotDetector::correct_offset(float raw) const {
  const float pos = (std::clamp(raw, -kLutRange, kLutRange) + kLutRange) * (0.5f * (kLutSize - 1) / kLutRange);
  const int i = std::min(static_cast<int>(pos), kLutSize - 2);
  const float f = pos - static_cast<float>(i);
  return offset_lut_[static_cast<std::size_t>(i)] * (1.0f - f) + offset_lut_[static_cast<std::size_t>(i + 1)] * f;
}

std::size_t DotDetector::detect(const IrFrame& frame, std::span<DetectedDot> out) {
  counters_ = {};
  if (check(frame) != IrFrameCheck::kOk) return 0;
  return detect_pixels(frame.pixels, frame.width, frame.height, frame.bits_per_pixel, 1.0, 1.0, out);
}

SPARSEFACE_X86_64_V3_CLONE std::size_t DotDetector::detect_pixels(const std::uint16_t* pixels, std::uint32_t width,
                                                                  std::uint32_t height, std::uint32_t bits_per_pixel,
                                                                  double value_scale, double frames_averaged,
                                                                  std::span<DetectedDot> out) {
  counters_ = {};
  if (pixels == nullptr || width < 5 || height < 5 || width > kIrFrameMaxWidth || height > kIrFrameMaxHeight ||
      !(value_scale > 0.0) || !(frames_averaged > 0.0)) {
    return 0;
  }
  const PhotometryConfig& ph = config_.photometry;
  // Noise model in output DN: var(S) = a S + b.
  const double gain = (ph.electrons_per_dn > 0.0 ? ph.electrons_per_dn : 1.0) * (bits_per_pixel == 8 ? 4.0 : 1.0);
  const double read_dn = ph.noise ? ph.read_noise_electrons / gain : 0.0;
  const float noise_a = ph.noise ? static_cast<float>(value_scale / (frames_averaged * gain)) : 0.0f;
  const float noise_b =
      static_cast<float>(value_scale * value_scale / frames_averaged * (read_dn * read_dn + 1.0 / 12.0));
  const float sigma_floor = static_cast<float>(0.5 * value_scale / std::sqrt(frames_averaged));
  const auto sigma_at = [&](float level) {
    return std::max(std::sqrt(noise_a * std::max(level, 0.0f) + noise_b), sigma_floor);
  };
  const float max_value = 32767.0f;
  const float k = options_.threshold_sigma;

  const std::uint32_t w = width, h = height;
  const std::uint32_t ncx = (w + kCell - 1) / kCell, ncy = (h + kCell - 1) / kCell;
  const std::uint32_t nbx = (w + kBlock - 1) / kBlock, nby = (h + kBlock - 1) / kBlock;

  // Pass 2: fine background (every other row) and the 3 x 3 local maxima
  // above the threshold, row by row with per-column thresholds (vectorised).
  std::int16_t* const thr_px = thr_px_.data();
  std::int16_t* const clip_px = clip_px_.data();
  std::uint16_t* const col_sum = col_sum_.data();
  std::uint16_t* const col_count = col_count_.data();
  std::uint32_t* const candidates = candidates_.data();
  const std::size_t max_candidates = candidates_.size();
  std::size_t n_candidates = 0;
  constexpr std::uint32_t kMargin = 2;           // the 5 x 5 centroid window
  const std::uint32_t full_chunks = w / kChunk;  // a partial last chunk is tested pixel by pixel
  static_assert(kIrFrameMaxWidth / kChunk <= 32, "a row's chunks are one 32-bit mask");
  // Per full chunk, its lanes inside the margin columns (a peak needs its
  // 5 x 5 window: kMargin <= x < w - kMargin); only the first and the last
  // chunk lose any.
  std::array<std::uint64_t, kIrFrameMaxWidth / kChunk> chunk_margin{};
  for (std::uint32_t chunk = 0; chunk < full_chunks; ++chunk) {
    const std::uint32_t x0 = chunk * kChunk, first = x0 < kMargin ? kMargin - x0 : 0, end = w - kMargin - x0;
    std::uint64_t m = ~std::uint64_t{0} << first;
    if (end < kChunk) m &= (std::uint64_t{1} << end) - 1;
    chunk_margin[chunk] = m;
  }
  const auto* const px16 = reinterpret_cast<const std::int16_t*>(pixels);
  std::int16_t* const row_min = row_min_.data();
  for (std::uint32_t by = 0; by < nby; ++by) {
    // Pass 1, one block row at a time so that pass 2 reads the same 16 rows
    // again from L1 (the frame arrives cold): 4 x 4 cell minima. Pixels are
    // compared as int16 (SSE2 has signed 16-bit min, max and compare; a
    // hostile value above 32767 only misplaces detections).
    std::int32_t* const block_sum = block_sum_.data();
    std::fill(block_sum, block_sum + nbx, 0);
    for (std::uint32_t cy = by * kCellsPerBlock; cy < std::min((by + 1) * kCellsPerBlock, ncy); ++cy) {
      const std::uint32_t y0 = cy * kCell;
      const std::int16_t* r0 = px16 + static_cast<std::size_t>(y0) * w;
      const std::int16_t* r1 = px16 + static_cast<std::size_t>(std::min(y0 + 1, h - 1)) * w;
      const std::int16_t* r2 = px16 + static_cast<std::size_t>(std::min(y0 + 2, h - 1)) * w;
      const std::int16_t* r3 = px16 + static_cast<std::size_t>(std::min(y0 + 3, h - 1)) * w;
      for (std::uint32_t x = 0; x < w; ++x) {
        const std::int16_t a = std::min(r0[x], r1[x]);
        const std::int16_t b = std::min(r2[x], r3[x]);
        row_min[x] = std::min(a, b);
      }
      for (std::uint32_t x = w; x < ncx * kCell; ++x) row_min[x] = row_min[w - 1];
      // Each block's cells in this strip: their minima, summed into the
      // block's total (integers: the order of the sums does not matter).
      for (std::uint32_t bx = 0; bx < nbx; ++bx) {
        const std::uint32_t cx0 = bx * kCellsPerBlock, n_cells = std::min(kCellsPerBlock, ncx - cx0);
        const std::int16_t* m = row_min + cx0 * kCell;
        const auto cell = [m](std::uint32_t c) {
          return static_cast<std::int32_t>(
              std::min(std::min(m[c * kCell], m[c * kCell + 1]), std::min(m[c * kCell + 2], m[c * kCell + 3])));
        };
        std::int32_t sum = 0;
        if (n_cells == kCellsPerBlock) {
          // A whole block is one 16-lane vector: two shuffled minima put
          // each cell's minimum in its first lane.
          const Peaks v = load16(m);
          const Peaks m2 = min16(v, __builtin_shuffle(v, kSwapPairs));
          const Peaks m4 = min16(m2, __builtin_shuffle(m2, kSwapHalves));
          sum = (static_cast<std::int32_t>(m4[0]) + m4[4]) + (static_cast<std::int32_t>(m4[8]) + m4[12]);
        } else {
          for (std::uint32_t c = 0; c < n_cells; ++c) sum += cell(c);
        }
        block_sum[bx] += sum;
      }
    }
    // Per block: coarse background, threshold and clip level. First the
    // mean of the block's cell minima, then the noise model over the whole
    // block row in one loop without calls (sqrt without errno: vectorised).
    const std::uint32_t cy0 = by * kCellsPerBlock, cy1 = std::min(cy0 + kCellsPerBlock, ncy);
    {
      const std::size_t b0 = static_cast<std::size_t>(by) * nbx;
      float* __restrict coarse_out = coarse_bg_.data() + b0;
      float* __restrict sigma_out = sigma_.data() + b0;
      std::int16_t* __restrict thr_out = threshold_.data() + b0;
      std::int16_t* __restrict clip_out = clip_.data() + b0;
      for (std::uint32_t bx = 0; bx < nbx; ++bx) {
        const std::uint32_t cx0 = bx * kCellsPerBlock, cx1 = std::min(cx0 + kCellsPerBlock, ncx);
        const float m = static_cast<float>(block_sum[bx]) / static_cast<float>((cy1 - cy0) * (cx1 - cx0));
        const float s0 = sigma_at(m);
        const float coarse = m + kMinOf16Bias * sigma_at(m + kMinOf16Bias * s0);
        const float s = sigma_at(coarse);
        coarse_out[bx] = coarse;
        sigma_out[bx] = s;
        thr_out[bx] = static_cast<std::int16_t>(std::clamp(coarse + k * s, 0.0f, max_value));
        clip_out[bx] = static_cast<std::int16_t>(std::clamp(coarse + kClipSigma * s, 0.0f, max_value));
      }
    }

    for (std::uint32_t bx = 0; bx < nbx; ++bx) {  // a block at a time (vector stores, no per-pixel index)
      const std::size_t b = static_cast<std::size_t>(by) * nbx + bx;
      const std::uint32_t x0 = bx * kBlock, n_px = std::min(kBlock, w - x0);
      std::fill_n(thr_px + x0, n_px, threshold_[b]);
      std::fill_n(clip_px + x0, n_px, clip_[b]);
    }
    std::fill(col_sum, col_sum + w, std::uint16_t{0});
    std::fill(col_count, col_count + w, std::uint16_t{0});
    for (std::uint32_t y = by * kBlock; y < std::min((by + 1) * kBlock, h); ++y) {
      const std::int16_t* row = px16 + static_cast<std::size_t>(y) * w;
      // The frame arrives cold (the simulator ran since): while this block
      // row is worked on from L1, fetch the next one's pixels.
      if (y + kBlock < h) {
        const auto* ahead = reinterpret_cast<const char*>(row + static_cast<std::size_t>(kBlock) * w);
        for (std::uint32_t off = 0; off < w * 2; off += 64) __builtin_prefetch(ahead + off);
      }
      if ((y & 1u) == 0) {
        // At most 8 rows of values <= clip (<= 8191 by the callers' scaling) per column: fits 16 bits.
        const std::int16_t* __restrict r = row;
        const std::int16_t* __restrict c = clip_px;
        std::uint16_t* __restrict sums = col_sum;
        std::uint16_t* __restrict counts = col_count;
        for (std::uint32_t x = 0; x < w; ++x) {
          const std::int16_t p = r[x];
          // All-ones where p <= clip: a mask, not a branch, so the loop vectorises.
          const auto below = static_cast<std::uint16_t>(-static_cast<int>(p <= c[x]));
          sums[x] = static_cast<std::uint16_t>(sums[x] + (static_cast<std::uint16_t>(p) & below));
          counts[x] = static_cast<std::uint16_t>(counts[x] + (below & 1u));
        }
      }
      if (y < kMargin || y + kMargin >= h) continue;
      // Early rejection: only the 64-pixel chunks where a pixel exceeds the
      // threshold (one compare per pixel, OR-ed in registers) get the 3 x 3
      // test. On a face which chunks fire follows no pattern a branch
      // predictor can learn, so the row's chunks are tested first into a bit
      // mask, the fired ones visited by their bits, and a chunk's peaks (all
      // 64 lanes' tests in one mask) written out without a branch each.
      const std::int16_t* __restrict thr = thr_px;
      const std::int16_t* up = row - w;
      const std::int16_t* dn = row + w;
      const auto push = [&](std::uint32_t x) {
        if (n_candidates < max_candidates) {
          candidates[n_candidates++] = (y << 16) | x;
        } else {
          ++counters_.overflow;
        }
      };
      // A lambda, not load16 itself: a call through a function pointer is
      // not inlined at -O0, and load16 returns a vector (see Peaks).
      const auto vector16 = [](const std::int16_t* p) __attribute__((always_inline)) { return load16(p); };
      std::uint32_t fired = 0;
      for (std::uint32_t chunk = 0; chunk < full_chunks; ++chunk)
        fired |= static_cast<std::uint32_t>(any_above(row, thr, chunk * kChunk, (chunk + 1) * kChunk)) << chunk;
      while (fired != 0) {
        const auto chunk = static_cast<std::uint32_t>(std::countr_zero(fired));
        fired &= fired - 1;
        // The test on 16 pixels at a time in registers. The first and last
        // groups read one pixel beyond the row (the frame's previous or next
        // row: y is inside the margin); the margin's lanes are dropped.
        const std::uint32_t x0 = chunk * kChunk;
        std::uint64_t peaks = 0;
        for (std::uint32_t part = 0; part < kChunk; part += 16) {
          const std::uint32_t x = x0 + part;
          peaks |= std::uint64_t{lane_bits(local_maxima<Peaks>(row + x, up + x, dn + x, thr + x, vector16))} << part;
        }
        peaks &= chunk_margin[chunk];
        if (n_candidates + kChunk <= max_candidates) {
          // Room for every peak a chunk can hold: the first four go to
          // consecutive slots, each counted only if it exists (countr_zero(0)
          // = 64 is written to a slot the next one overwrites). A chunk
          // rarely has more: the default pattern's 7,500 dots over 480 rows
          // put about 1.6 peaks on a row's 64 pixels.
          for (int slot = 0; slot < 4; ++slot) {
            candidates[n_candidates] = (y << 16) | (x0 + static_cast<std::uint32_t>(std::countr_zero(peaks)));
            n_candidates += peaks != 0 ? 1u : 0u;
            peaks &= peaks - 1;
          }
        }
        while (peaks != 0) {
          push(x0 + static_cast<std::uint32_t>(std::countr_zero(peaks)));
          peaks &= peaks - 1;
        }
      }
      if (full_chunks * kChunk < w) {
        // The frame's partial last chunk, one pixel at a time (a 16-pixel
        // group could read past the frame's end on its last rows).
        const std::uint32_t chunk = full_chunks;
        if (!any_above(row, thr, chunk * kChunk, w)) continue;
        const std::uint32_t x0 = std::max(chunk * kChunk, kMargin), x1 = w - kMargin;
        const auto pixel = [](const std::int16_t* p) { return *p; };
        for (std::uint32_t x = x0; x < x1; ++x) {
          if (local_maxima<std::int16_t>(row + x, up + x, dn + x, thr + x, pixel)) push(x);
        }
      }
    }
    for (std::uint32_t bx = 0; bx < nbx; ++bx) {
      const std::size_t b = static_cast<std::size_t>(by) * nbx + bx;
      const std::uint32_t x0 = bx * kBlock, x1 = std::min(x0 + kBlock, w);
      std::uint32_t sum = 0, count = 0;
      for (std::uint32_t x = x0; x < x1; ++x) {
        sum += col_sum[x];
        count += col_count[x];
      }
      const std::uint32_t rows = (std::min((by + 1) * kBlock, h) - by * kBlock + 1) / 2;
      // A clipped mean needs enough background pixels; otherwise keep the coarse level.
      if (count * 4 >= rows * (x1 - x0)) {
        const float mean = static_cast<float>(sum) / static_cast<float>(count);
        // The clip at +2.5 sigma lowers a Gaussian's mean by 0.018 sigma.
        background_[b] = mean + 0.018f * sigma_[b];
      } else {
        background_[b] = coarse_bg_[b];
      }
      sigma_[b] = sigma_at(background_[b]);
    }
  }
  counters_.candidates = static_cast<std::uint32_t>(n_candidates);

  // Pass 3: sub-pixel centres of the candidates, eight at a time, one per
  // lane of a vector (GCC vector extensions: ymm in the x86-64-v3 clone, two
  // xmm in the baseline, NEON on aarch64). Every lane runs the same float
  // operations in the same order as a one-candidate loop would, and the
  // file is built with -ffp-contract=off, so a dot's centre does not depend
  // on the lane or the ISA; gates become masks, the offset table and the
  // output stay per lane.
  using Vec = float __attribute__((vector_size(32)));
  using Mask = std::int32_t __attribute__((vector_size(32)));
  constexpr int kLanes = 8;
  // always_inline: a lambda is not cloned with detect_pixels (see Peaks).
  const auto splat = [](float v) __attribute__((always_inline)) { return Vec{} + v; };
  const auto select = [](Mask m, Vec a, Vec b) __attribute__((always_inline)) { return m ? a : b; };
  const auto clamp1 = [&](Vec v) __attribute__((always_inline)) {  // std::clamp(v, -1, 1) lane by lane
    return select(v < -1.0f, splat(-1.0f), select(1.0f < v, splat(1.0f), v));
  };
  const float inv_gain_pixel = noise_a;  // shot-noise variance per DN of signal
  const float max_chi2 = options_.max_shape_chi2;
  const float shape_tol2 = options_.shape_tolerance * options_.shape_tolerance;
  std::size_t n_out = 0;
  for (std::size_t c0 = 0; c0 < n_candidates; c0 += kLanes) {
    const std::size_t lanes = std::min<std::size_t>(kLanes, n_candidates - c0);
    // Gather: per lane the 5 x 5 window minus the bilinear background
    // between block centres (q[j * 5 + i] is pixel (x + i - 2, y + j - 2))
    // and the block's noise sigma. Missing lanes repeat the last candidate.
    // The pixels are transposed as integers, converted and
    // background-subtracted a vector at a time: each window row is eight
    // pixels a lane, loaded whole and transposed in registers (an 8 x 8
    // transpose of 16-bit lanes, the five columns the window needs); a lane
    // whose last load would pass the end of the pixels (the frame's last
    // rows, right edge) sends the group through a store per pixel instead.
    alignas(32) float bgs[kLanes], sigmas[kLanes];
    std::uint32_t xs[kLanes], ys[kLanes];
    const std::uint16_t* bases[kLanes];
    bool whole_rows = true;
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::uint32_t packed = candidates[c0 + std::min(l, lanes - 1)];
      const std::uint32_t x = packed & 0xffffu, y = packed >> 16;
      xs[l] = x;
      ys[l] = y;
      const float fx =
          std::clamp((static_cast<float>(x) - (kBlock - 1) * 0.5f) / kBlock, 0.0f, static_cast<float>(nbx - 1));
      const float fy =
          std::clamp((static_cast<float>(y) - (kBlock - 1) * 0.5f) / kBlock, 0.0f, static_cast<float>(nby - 1));
      const std::uint32_t bx0 = std::min(static_cast<std::uint32_t>(fx), nbx - 1);
      const std::uint32_t by0 = std::min(static_cast<std::uint32_t>(fy), nby - 1);
      const std::uint32_t bx1 = std::min(bx0 + 1, nbx - 1), by1 = std::min(by0 + 1, nby - 1);
      const float ax = fx - static_cast<float>(bx0), ay = fy - static_cast<float>(by0);
      const float* bg0 = background_.data() + static_cast<std::size_t>(by0) * nbx;
      const float* bg1 = background_.data() + static_cast<std::size_t>(by1) * nbx;
      const float bg =
          (bg0[bx0] * (1.0f - ax) + bg0[bx1] * ax) * (1.0f - ay) + (bg1[bx0] * (1.0f - ax) + bg1[bx1] * ax) * ay;
      bgs[l] = bg;
      sigmas[l] = sigma_[static_cast<std::size_t>(y / kBlock) * nbx + x / kBlock];
      bases[l] = pixels + static_cast<std::size_t>(y - 2) * w + (x - 2);
      // The last row's load covers pixels x - 2 .. x + 5 of row y + 2.
      whole_rows &= static_cast<std::size_t>(y + 2) * w + x + 6 <= static_cast<std::size_t>(w) * h;
    }
    Vec bg, sigma;
    std::memcpy(&bg, bgs, sizeof bg);
    std::memcpy(&sigma, sigmas, sizeof sigma);
    using Pixels = std::uint16_t __attribute__((vector_size(16)));
    Vec q[25];
    if (whole_rows) {
      const auto zip = [](Pixels a, Pixels b, Pixels order) __attribute__((always_inline)) {
        return __builtin_shuffle(a, b, order);
      };
      constexpr Pixels kLo16 = {0, 8, 1, 9, 2, 10, 3, 11}, kHi16 = {4, 12, 5, 13, 6, 14, 7, 15};
      constexpr Pixels kLo32 = {0, 1, 8, 9, 2, 3, 10, 11}, kHi32 = {4, 5, 12, 13, 6, 7, 14, 15};
      constexpr Pixels kLo64 = {0, 1, 2, 3, 8, 9, 10, 11}, kHi64 = {4, 5, 6, 7, 12, 13, 14, 15};
      for (int j = 0; j < 5; ++j) {
        Pixels r[kLanes];
        for (std::size_t l = 0; l < kLanes; ++l)
          std::memcpy(&r[l], bases[l] + static_cast<std::size_t>(j) * w, sizeof r[l]);
        // t: lanes paired (a0 b0 a1 b1 ...), u: in fours, then columns: col[i] is pixel i of every lane.
        const Pixels t0 = zip(r[0], r[1], kLo16), t1 = zip(r[0], r[1], kHi16), t2 = zip(r[2], r[3], kLo16),
                     t3 = zip(r[2], r[3], kHi16), t4 = zip(r[4], r[5], kLo16), t5 = zip(r[4], r[5], kHi16),
                     t6 = zip(r[6], r[7], kLo16), t7 = zip(r[6], r[7], kHi16);
        const Pixels u0 = zip(t0, t2, kLo32), u1 = zip(t0, t2, kHi32), u2 = zip(t1, t3, kLo32);
        const Pixels u4 = zip(t4, t6, kLo32), u5 = zip(t4, t6, kHi32), u6 = zip(t5, t7, kLo32);
        const Pixels col[5] = {zip(u0, u4, kLo64), zip(u0, u4, kHi64), zip(u1, u5, kLo64), zip(u1, u5, kHi64),
                               zip(u2, u6, kLo64)};
        for (int i = 0; i < 5; ++i) q[j * 5 + i] = __builtin_convertvector(col[i], Vec) - bg;
      }
    } else {
      alignas(16) std::uint16_t window[25][kLanes];
      for (std::size_t l = 0; l < kLanes; ++l) {
        for (int j = 0; j < 5; ++j) {
          const std::uint16_t* r = bases[l] + static_cast<std::size_t>(j) * w;
          for (int i = 0; i < 5; ++i) window[j * 5 + i][l] = r[i];
        }
      }
      for (int tap = 0; tap < 25; ++tap) {
        Pixels p;
        std::memcpy(&p, window[tap], sizeof p);
        q[tap] = __builtin_convertvector(p, Vec) - bg;
      }
    }
    const auto at = [&](int j, int i) __attribute__((always_inline))->const Vec& { return q[j * 5 + i]; };

    // Three-point profiles of the central 3 x 3.
    const Vec sx0 = at(1, 1) + at(2, 1) + at(3, 1), sx1 = at(1, 2) + at(2, 2) + at(3, 2),
              sx2 = at(1, 3) + at(2, 3) + at(3, 3);
    const Vec sy0 = at(1, 1) + at(1, 2) + at(1, 3), sy1 = at(2, 1) + at(2, 2) + at(2, 3),
              sy2 = at(3, 1) + at(3, 2) + at(3, 3);
    const Vec total = sx0 + sx1 + sx2;
    // Width gate: the centre profile pixel over its two neighbours is 0.75..0.87
    // for a pixel-integrated Gaussian of sigma 0.9 (a hot pixel: far more, a
    // blur or a merged pair: less).
    // The bounds are widened by the noise of the profiles (three pixels each).
    const Vec sidex = sx0 + sx2, sidey = sy0 + sy2;
    const Vec slack = kRatioSlackSigma * sigma;
    const Mask width_ok = (total > 0.0f) & (sx1 > 0.0f) & (sy1 > 0.0f) & (sx1 >= min_ratio_ * sidex - slack) &
                          (sx1 <= max_ratio_ * sidex + slack) & (sy1 >= min_ratio_ * sidey - slack) &
                          (sy1 <= max_ratio_ * sidey + slack);
    // Separability: a spot's 3 x 3 is the outer product of its profiles.
    const Vec inv_total = 1.0f / total;
    const Vec sx[3] = {sx0, sx1, sx2}, sy[3] = {sy0, sy1, sy2};
    Vec residual = splat(0.0f);
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) {
        const Vec e = at(j + 1, i + 1) - sx[i] * sy[j] * inv_total;
        residual += e * e;
      }
    }
    const Vec amplitude = at(2, 2);
    const Vec pixel_var = sigma * sigma + inv_gain_pixel * total * (1.0f / 9.0f);
    const Mask shape_ok = width_ok & (residual <= max_chi2 * pixel_var + shape_tol2 * amplitude * amplitude);
    // Start: the centroid of the 3-pixel profiles; then one matched-filter
    // step over the 5 x 5 (Gaussian-weighted centroid, over-relaxed: see the
    // constructor).
    const Vec t0x = (sx2 - sx0) * inv_total, t0y = (sy2 - sy0) * inv_total;
    // Gaussian weights up to a common factor (it cancels in the centroid):
    // exp(-(i - t)^2 / 2 s^2) ~ exp(-i^2 / 2 s^2) * r^i, r = exp(t / s^2).
    const Vec ex = clamp1(t0x) * inv_sw2_, ey = clamp1(t0y) * inv_sw2_;
    const Vec rx = exp_small(ex), ry = exp_small(ey), irx = exp_small(-ex), iry = exp_small(-ey);
    const Vec wx[5] = {k2_ * irx * irx, k1_ * irx, splat(1.0f), k1_ * rx, k2_ * rx * rx};
    const Vec wy[5] = {k2_ * iry * iry, k1_ * iry, splat(1.0f), k1_ * ry, k2_ * ry * ry};
    Vec px[5] = {}, py[5] = {};
    for (int j = 0; j < 5; ++j) {
      for (int i = 0; i < 5; ++i) {
        px[i] += at(j, i) * wy[j];
        py[j] += at(j, i) * wx[i];
      }
    }
    Vec nx = splat(0.0f), mx = splat(0.0f), ny = splat(0.0f), my = splat(0.0f);
    for (int i = 0; i < 5; ++i) {
      const float off = static_cast<float>(i - 2);
      nx += px[i] * wx[i];
      mx += px[i] * wx[i] * off;
      ny += py[i] * wy[i];
      my += py[i] * wy[i] * off;
    }
    const Mask ok = shape_ok & (nx > 0.0f) & (ny > 0.0f);
    const Vec raw_x = relax_ * (mx / nx - t0x) + t0x, raw_y = relax_ * (my / ny - t0y) + t0y;

    for (std::size_t l = 0; l < lanes; ++l) {
      if (ok[l] == 0) {
        ++counters_.rejected_shape;
        continue;
      }
      if (n_out >= out.size()) {
        ++counters_.overflow;
        continue;
      }
      DetectedDot& d = out[n_out++];
      d.u = static_cast<float>(xs[l]) + correct_offset(raw_x[l]);
      d.v = static_cast<float>(ys[l]) + correct_offset(raw_y[l]);
      d.amplitude = amplitude[l];
      d.noise = sigma[l];
    }
  }
  return n_out;
}

}  // namespace sparseface
