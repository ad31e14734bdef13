// The speckle decoder: one IR frame of the projector's dots -> a SparseFrame
// of 3D points in the camera frame (mm) with a confidence per point.
//
// Geometry (capture/sensor_config.h): the projector sits at (+baseline, 0, 0)
// with axes parallel to the camera's, so a dot stays on its reference row v
// and moves along it: u = u_ref + f B (1 / Z - 1 / Z0), Z0 the reference
// distance. Per frame:
//  1. DotDetector: sub-pixel dot centres (capture/decode/dot_detector.h).
//  2. Candidates: the reference dots within the row tolerance of the dot's
//     row (row_tolerance_px, wider for weak dots) whose disparity
//     d = u - u_ref puts Z inside [min_depth, max_depth] (none: out_of_range).
//     Each goes into a histogram of disparities (bins of >= 1 px) of its
//     8 x 8 px tile.
//  3. Votes: a candidate's support is the number of candidates of the other
//     dots in the 3 x 3 tiles around it (about 24 x 24 px) within one bin of
//     its disparity: neighbours on the same surface see nearly the same shift,
//     a wrong candidate's shift is random. The best-supported candidate wins
//     if it beats the runner-up and has min_support votes; a reference dot
//     claimed twice goes to the better supported detection.
//  4. Consistency: the same vote against the neighbours' choices of step 3
//     (a dot whose choice disagrees with them is an outlier; a dot left
//     ambiguous may be recovered); a choice needs min_agree agreeing
//     neighbours, or min_support of them and half of those that chose.
//  4b. Growth: a dot still undecided (at the silhouette or beside a depth
//     step, where its voters are on one side only) takes the one candidate
//     that min_grow decoded neighbours agree with closely.
//  5. Precision and refinement: each dot's disparity sigma from its SNR
//     (centroid_noise_factor / SNR) and the reference's; where that gives a
//     depth sigma above refine_sigma_z_mm (far, dark or grazing dots), the
//     disparity is fused with a weighted quadratic through the agreeing
//     decoded neighbours of the 3 x 3 tiles around it (inverse variance,
//     tapered at refine_radius_px; a quadratic, not a plane, so that a face's
//     curvature does not bias it: local_surface_fit.h; its variance inflated by
//     its residual chi^2), and where that leaves it too uncertain, of the 5 x 5
//     tiles (at most max_wide_refinements a frame). Points still above
//     max_sigma_z_mm are not output: at the far end of the range a dot is
//     dropped rather than emitted with a large error (how many:
//     bench/README.md, "Accuracy, the sensor protocol").
//  6. Depth 1 / Z = 1 / Z0 + d / (f B), point Z ((u - cx) / f, (v - cy) / f, 1),
//     confidence from the agreeing votes, the share of voters agreeing and
//     the depth sigma (from the SNR).
// Every detected dot ends in one of decoded, ambiguous (a tie, or a reference
// dot taken by a better detection), out_of_range, inconsistent (too few
// agreeing neighbours) or uncertain (too imprecise); last_outcomes() says which.
//
// Cost: no allocation per frame (an error value's message aside); the votes
// are branch-free sums over the tiles' histograms (no neighbour lists), so
// matching is linear in the dots. Times: bench/README.md, "Time per frame".
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "capture/decode/dot_detector.h"
#include "capture/decode/reference_pattern.h"
#include "frames/ir_frame.h"
#include "common/aligned_buffer.h"
#include "common/result.h"
#include "frames/sparse_frame.h"

namespace sparseface {

struct DecodeStats {
  std::uint32_t detected = 0, decoded = 0, ambiguous = 0, out_of_range = 0, inconsistent = 0;
  std::uint32_t grown = 0;  // matched by step 4b (growth) rather than the votes (step 6 may still drop them)
};

// What became of one detection (the counts of DecodeStats, per dot).
enum class DotOutcome : std::uint8_t {
  kDecoded,       // a point in the output
  kAmbiguous,     // a tie, or its reference dot went to a better detection
  kOutOfRange,    // no reference dot puts it inside the depth range
  kInconsistent,  // too few neighbours agree with its choice
  kUncertain,     // matched, but too imprecise: depth sigma above max_sigma_z_mm (refined) or max_own_sigma_z_mm
                  // (its own), or the frame was full; counted in DecodeStats::inconsistent
};

struct SpeckleDecoderOptions {
  DotDetectorOptions detector;
  float row_tolerance_px = 0.4f;  // |v - v_ref| of a candidate (wider for weak dots, at most 1 px)
  std::uint32_t min_support = 2;
  std::uint32_t min_agree = 3;
  float centroid_noise_factor = 1.0f;        // a centroid's sigma is this / SNR px (SNR: peak / noise; measured)
  float reference_sigma_px = 0.03f;          // the calibrated reference's sigma
  std::uint32_t min_grow = 1;                // step 4b: decoded neighbours that must agree (0: no growth)
  float grow_tolerance_px = 0.5f;            // their disparity within this of the candidate's ...
  float grow_slope = 0.08f;                  // ... plus this per px of their distance
  float refine_sigma_z_mm = 0.6f;            // refine dots whose depth sigma exceeds this
  float refine_radius_px = 6.0f;             // the refinement's weights fall as 1 / (1 + (r / this)^2)
  std::uint32_t max_wide_refinements = 128;  // second tries over 5 x 5 tiles per frame (their time is bounded)
  // Output no point whose depth sigma (after refinement) exceeds this: at
  // 2 mm a point at the limit is > 5 mm off 1.2% of the time. Looser limits
  // kept more points on faces but let outliers through on a far wall behind
  // a sphere (the trials: bench/README.md, "Choice of the decoder's limits").
  float max_sigma_z_mm = 2.0f;
  // ... and none whose own measurement's sigma exceeds this, however well
  // its neighbours predict it: the centroid's sigma model (1 / SNR) holds
  // for clear spots, not for those near the detection threshold (a looser
  // limit let outliers through on that wall: the same section).
  float max_own_sigma_z_mm = 4.0f;
  float full_confidence_votes = 6.0f;  // agreeing neighbours at which the vote factor saturates
};

class SpeckleDecoder {
 public:
  static constexpr std::size_t kMaxDots = 16384;    // detections kept per frame
  static constexpr std::size_t kMaxCandidates = 8;  // reference candidates per dot

  // Builds the row index of the reference and allocates all scratch.
  explicit SpeckleDecoder(ReferencePattern reference, const SpeckleDecoderOptions& options = {});

  // Never trusts its input: check(frame) != kOk, or a size different from the
  // calibration, is an error value (counted in frames_rejected()), and `out`
  // is left an empty, sealed frame. No heap allocation.
  Status decode(const IrFrame& frame, SparseFrame& out, DecodeStats* stats = nullptr);

  const ReferencePattern& reference() const { return reference_; }
  const SpeckleDecoderOptions& options() const { return options_; }
  std::uint64_t frames_rejected() const { return frames_rejected_; }
  // The last frame's detections (diagnostics, tests).
  std::span<const DetectedDot> last_dots() const { return {dots_.data(), n_dots_}; }
  // The last frame's outcome of each detection, in last_dots() order.
  std::span<const DotOutcome> last_outcomes() const { return {outcome_.data(), n_dots_}; }
  // The last frame's reference candidates, in all.
  std::size_t last_candidate_count() const { return n_dots_ ? cand_begin_[n_dots_] : 0; }

 private:
  // decode()'s steps (numbered as in the comment at the top), in order, each
  // on the scratch below for the frame's n_dots_ detections. All are inlined
  // into decode(), so that each of its target clones compiles them for its
  // target (common/target_clones.h).
  inline void detect_dots(const IrFrame& frame);   // 1: dots_, n_dots_, tile_ (and prefetches)
  inline void collect_candidates();                // 2: cand_begin_, cand_ref_, cand_disp_, cand_bin_, cand_hist_
  inline void vote_on_candidates();                // 3: choice_, support_, owner_
  inline void check_consistency(DecodeStats& st);  // 4: final_, agree_, voters_, outcome_, owner_; histograms emptied
  inline void sort_decoded_by_tile();              // 4: tile_count_, tile_items_ (the dots step 4 decoded)
  inline void grow_at_edges(DecodeStats& st);      // 4b: final_, owner_, agree_, voters_ of dots left inconsistent
  inline void refine_disparities();                // 5: disp_, var_, inv_var_, refined_, refined_var_
  inline std::uint32_t emit_points(SparseFrame& out, DecodeStats& st);  // 6: out's points, their count
  // The votes of the 3 x 3 tiles around `tile` for `bin`: histograms of kBins
  // bytes a tile, `row` bytes from one row of tiles to the next.
  static inline std::uint32_t votes(const std::uint8_t* hist, std::uint32_t tile, std::uint32_t bin,
                                    std::ptrdiff_t row);

  ReferencePattern reference_;
  SpeckleDecoderOptions options_;
  DotDetector detector_;
  std::uint64_t frames_rejected_ = 0;
  bool usable_ = false;

  // Geometry.
  float f_ = 0, cx_ = 0, cy_ = 0, inv_fb_ = 0, min_disparity_ = 0, max_disparity_ = 0;
  float min_depth_ = 0, max_depth_ = 0;

  // Reference, sorted by (nearest row, u).
  std::vector<float> ref_u_, ref_v_, ref_inv_z0_;  // inv_z0 = 1 / Z0 - u_ref / (f B)
  std::vector<std::uint32_t> row_begin_;           // height + 1

  // Per row and 8-px bucket of u: the first reference dot at or right of it.
  static constexpr std::uint32_t kRefBuckets = kIrFrameMaxWidth / 8 + 1;
  static constexpr float kRefBucketScale = 1.0f / 8.0f;
  static constexpr float kRefBucketMax = static_cast<float>(kRefBuckets - 1);
  std::vector<std::uint32_t> ref_bucket_;

  // Voting tiles and disparity bins.
  static constexpr std::uint32_t kTile = 8;   // px; a dot's voters are in the 3 x 3 tiles around it
  static constexpr std::uint32_t kBins = 64;  // per tile, with an empty bin at each end
  std::uint32_t tiles_x_ = 0, tiles_y_ = 0;
  std::uint32_t refine_tiles_ = 1;  // tiles on each side searched by the refinement
  std::uint32_t wide_tiles_ = 2;    // ... and by its second try for a dot still too uncertain
  float bin_width_ = 1.0f;

  // Per-frame scratch.
  std::vector<DetectedDot> dots_;
  std::size_t n_dots_ = 0;
  std::vector<std::uint32_t> tile_;        // per dot, in the bordered tile grid
  std::vector<std::uint32_t> cand_begin_;  // n + 1, packed
  std::vector<std::uint32_t> cand_ref_;
  std::vector<float> cand_disp_;
  std::vector<std::uint8_t> cand_bin_;
  // Per tile and bin, a tile's bins on one cache line (its votes read three
  // lines, its prefetches fetch those): candidates and first-round choices
  // (zero between frames).
  AlignedBuffer<std::uint8_t> cand_hist_, chosen_hist_;
  std::vector<std::uint8_t> chosen_count_;  // per tile
  std::vector<std::int32_t> choice_;        // round 1: candidate index (global), -1 none
  std::vector<std::uint16_t> support_;
  std::vector<std::int32_t> final_;  // round 2
  std::vector<std::uint16_t> agree_;
  std::vector<std::uint16_t> voters_;
  std::vector<DotOutcome> outcome_;
  std::vector<std::int32_t> owner_;        // per reference dot
  std::vector<std::uint32_t> tile_count_;  // decoded dots per tile, then their start
  std::vector<std::uint32_t> tile_items_;
  std::vector<float> disp_, var_, refined_,
      refined_var_;             // per dot: disparity and its variance (px^2), raw and refined
  std::vector<float> inv_var_;  // 1 / var_
};

}  // namespace sparseface
