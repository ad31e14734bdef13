// Dot detection for the speckle decoder: finds the projector's dots in one IR
// frame and measures each one's sub-pixel centre.
//
// Method (one pass over the pixels, 16-row block rows at a time: steps 1 and
// 2 per block row, so the second reads the rows from L1; nothing allocated per
// frame; pixels are handled as int16 so that SSE2 has min, max and compares):
//  1. Background, coarse: the minimum of every 4 x 4 cell; per 16 x 16 block
//     the mean of its 16 cell minima plus the expected bias of a minimum of
//     16 noisy samples (1.77 sigma). Noise sigma comes from the sensor's
//     photometry (shot noise of the background + read noise + quantisation,
//     in DN at the frame's bit depth). Each block gets a detection threshold
//     (background + threshold_sigma * sigma) and a clip level (background +
//     2.5 sigma).
//  2. One pass over the rows: on every other row, per column, the sum and
//     count of the pixels at or below the clip level (per block: the fine
//     background, a clipped mean, bilinear between block centres later); on
//     every row one compare per pixel against the threshold, and only in the
//     64-pixel chunks where one exceeds it the 3 x 3 local-maximum test, 16
//     pixels at a time in registers, read as a bit mask (SSE2's byte mask on
//     x86-64; one pixel at a time in a frame's partial last chunk).
//  3. Per candidate (a 5 x 5 window minus the background): a width gate on
//     the 3-pixel profiles (centre / neighbours, widened by the noise), a
//     separability gate (the 3 x 3 against the outer product of its profiles:
//     a hot pixel on or beside a spot, two merged spots fail it), then the
//     centre: the 3-pixel centroid as a start and one over-relaxed step of the
//     Gaussian-weighted centroid over the 5 x 5 (the matched filter, the
//     maximum-likelihood centre in background-limited noise), and a table
//     built at construction that removes the remaining bias for a
//     pixel-integrated Gaussian of photometry.spot_sigma_px. Eight
//     candidates at a time, one per vector lane, each lane computing exactly
//     what a one-candidate loop would (the same bytes on every ISA).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "frames/ir_frame.h"
#include "capture/sensor_config.h"

namespace sparseface {

struct DetectedDot {
  float u = 0.0f, v = 0.0f;  // sub-pixel centre; pixel (0, 0) is the centre of the top-left pixel
  float amplitude = 0.0f;    // background-subtracted peak, DN
  float noise = 0.0f;        // background noise sigma at the dot, DN (amplitude / noise is the SNR)
};

struct DotDetectorOptions {
  float threshold_sigma = 3.5f;     // a peak pixel must exceed the background by this many sigmas
  float min_spot_sigma_px = 0.55f;  // width gate: the profile ratios of spots this narrow ...
  float max_spot_sigma_px = 1.8f;   // ... and this wide bound those accepted (a hot pixel is narrower)
  // Separability gate: sum of squared residuals of the 3 x 3 against the
  // outer product of its profiles, in units of the per-pixel noise variance,
  // plus a model term (shape_tolerance * amplitude)^2.
  float max_shape_chi2 = 40.0f;
  float shape_tolerance = 0.12f;
  std::size_t max_candidates = 1u << 16;  // local maxima kept per frame (noise floods are cut here)
};

class DotDetector {
 public:
  // Preallocates for the largest frame (kIrFrameMaxWidth x kIrFrameMaxHeight).
  explicit DotDetector(const SensorConfig& config, const DotDetectorOptions& options = {});

  // Writes up to out.size() dots, returns the count. A frame that fails
  // check() gives 0 dots.
  std::size_t detect(const IrFrame& frame, std::span<DetectedDot> out);

  // The same on raw pixels that are `value_scale` times the mean of
  // `frames_averaged` exposures at `bits_per_pixel` (the calibration path: a
  // sum of frames). Values must stay <= 8191 for the background sums. Sizes
  // above the maximum (or below 5 x 5) give 0 dots.
  std::size_t detect_pixels(const std::uint16_t* pixels, std::uint32_t width, std::uint32_t height,
                            std::uint32_t bits_per_pixel, double value_scale, double frames_averaged,
                            std::span<DetectedDot> out);

  // What the last call saw (diagnostics).
  struct Counters {
    std::uint32_t candidates = 0;      // local maxima above the threshold
    std::uint32_t rejected_shape = 0;  // failed the width or separability gate
    std::uint32_t overflow = 0;        // candidates or dots beyond the capacities
  };
  const Counters& last_counters() const { return counters_; }
  const DotDetectorOptions& options() const { return options_; }

 private:
  float correct_offset(float raw) const;

  SensorConfig config_;
  DotDetectorOptions options_;
  Counters counters_;
  // Raw log-parabola offset -> true offset for a pixel-integrated Gaussian.
  static constexpr int kLutSize = 1025;
  static constexpr float kLutRange = 1.0f;  // raw offsets in [-kLutRange, kLutRange]
  std::array<float, kLutSize> offset_lut_{};
  float relax_ = 2.0f;                            // over-relaxation of the weighted-centroid step
  float inv_sw2_ = 1.0f, k1_ = 0.0f, k2_ = 0.0f;  // weights: 1 / s^2, exp(-1 / 2 s^2), exp(-4 / 2 s^2)
  float min_ratio_ = 0.0f, max_ratio_ = 0.0f;     // width gate on the centre profile pixel

  std::vector<std::int16_t> row_min_;    // one 4-row strip's column minima
  std::vector<std::int32_t> block_sum_;  // one block row's sums of its 4 x 4 cell minima, per block
  std::vector<std::int16_t> threshold_;  // per 16 x 16 block: a candidate is > this
  std::vector<std::int16_t> clip_;       // per block: background pixels are <= this
  std::vector<float> coarse_bg_;         // per block
  std::vector<float> background_;        // per block: fine background
  std::vector<float> sigma_;             // per block: noise sigma at the background
  std::vector<std::int16_t> thr_px_;     // one block row's threshold and clip, per column
  std::vector<std::int16_t> clip_px_;
  std::vector<std::uint16_t> col_sum_;  // one block row's background accumulators, per column
  std::vector<std::uint16_t> col_count_;
  std::vector<std::uint32_t> candidates_;  // y << 16 | x
};

}  // namespace sparseface
