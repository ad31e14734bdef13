#include "capture/decode/speckle_decoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "capture/decode/local_surface_fit.h"
#include "common/target_clones.h"

namespace sparseface {

SpeckleDecoder::SpeckleDecoder(ReferencePattern reference, const SpeckleDecoderOptions& options)
    : reference_(std::move(reference)), options_(options), detector_(reference_.config, options.detector) {
  const SensorConfig& cfg = reference_.config;
  const std::uint32_t width = cfg.camera.width, height = cfg.camera.height;
  const double f = cfg.camera.focal_px, fb = cfg.camera.focal_px * cfg.projector.baseline_mm;
  usable_ = width >= 3 && height >= 3 && width <= kIrFrameMaxWidth && height <= kIrFrameMaxHeight && f > 0.0 &&
            fb > 0.0 && cfg.reference_distance_mm > 0.0 && cfg.min_depth_mm > 0.0 &&
            cfg.max_depth_mm > cfg.min_depth_mm && std::isfinite(cfg.max_depth_mm) && !reference_.dots.empty();
  if (!usable_) return;

  f_ = static_cast<float>(f);
  cx_ = static_cast<float>(cfg.camera.cx);
  cy_ = static_cast<float>(cfg.camera.cy);
  inv_fb_ = static_cast<float>(1.0 / fb);
  const double inv_z0 = 1.0 / cfg.reference_distance_mm;
  min_disparity_ = static_cast<float>(fb * (1.0 / cfg.max_depth_mm - inv_z0));
  max_disparity_ = static_cast<float>(fb * (1.0 / cfg.min_depth_mm - inv_z0));
  min_depth_ = static_cast<float>(cfg.min_depth_mm);
  max_depth_ = static_cast<float>(cfg.max_depth_mm);

  // Reference dots sorted by (nearest row, u).
  const auto row_of = [height](float v) {
    const float r = std::floor(v + 0.5f);
    return static_cast<std::uint32_t>(std::clamp(r, 0.0f, static_cast<float>(height - 1)));
  };
  std::vector<std::uint32_t> order;
  order.reserve(reference_.dots.size());
  for (std::uint32_t i = 0; i < reference_.dots.size(); ++i) {
    const Eigen::Vector2f& d = reference_.dots[i];
    if (std::isfinite(d.x()) && std::isfinite(d.y())) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    const Eigen::Vector2f &da = reference_.dots[a], &db = reference_.dots[b];
    const std::uint32_t ra = row_of(da.y()), rb = row_of(db.y());
    return ra != rb ? ra < rb : da.x() < db.x();
  });
  const std::size_t n_ref = order.size();
  ref_u_.resize(n_ref);
  ref_v_.resize(n_ref);
  ref_inv_z0_.resize(n_ref);
  row_begin_.assign(height + 1, 0);
  for (std::size_t k = 0; k < n_ref; ++k) {
    const Eigen::Vector2f& d = reference_.dots[order[k]];
    ref_u_[k] = d.x();
    ref_v_[k] = d.y();
    ref_inv_z0_[k] = static_cast<float>(inv_z0 - static_cast<double>(d.x()) / fb);
    ++row_begin_[row_of(d.y()) + 1];
  }
  std::partial_sum(row_begin_.begin(), row_begin_.end(), row_begin_.begin());

  // Per row, where the reference dots with u >= each 8-px bucket begin.
  ref_bucket_.assign(static_cast<std::size_t>(height) * kRefBuckets, 0);
  for (std::uint32_t r = 0; r < height; ++r) {
    std::uint32_t j = row_begin_[r];
    ref_bucket_[static_cast<std::size_t>(r) * kRefBuckets] = j;
    for (std::uint32_t b = 1; b < kRefBuckets; ++b) {  // bucket 0 starts the row (u < 0 included)
      const float u0 = static_cast<float>(b) / kRefBucketScale;
      while (j < row_begin_[r + 1] && ref_u_[j] < u0) ++j;
      ref_bucket_[static_cast<std::size_t>(r) * kRefBuckets + b] = j;
    }
  }

  // Disparity bins: at least 1 px, and the range in kBins - 2 of them.
  bin_width_ = std::max(1.0f, (max_disparity_ - min_disparity_) / static_cast<float>(kBins - 3));
  tiles_x_ = (width + kTile - 1) / kTile;
  tiles_y_ = (height + kTile - 1) / kTile;
  // The refinement's neighbours: the tiles within its taper radius (3 x 3 at
  // 6 px). Farther ones would weigh little and cost most of the refinement's
  // time (a quadratic's 36 moment products each), and they let more of the bias of
  // a curved surface through; the 5 x 5 serve only as a second try (step 5).
  refine_tiles_ = static_cast<std::uint32_t>(std::clamp(std::ceil(options_.refine_radius_px / kTile), 1.0f, 4.0f));
  wide_tiles_ = std::min(refine_tiles_ + 1, 4u);
  const std::size_t tiles = static_cast<std::size_t>(tiles_x_ + 2) * (tiles_y_ + 2);

  // Scratch.
  dots_.resize(kMaxDots);
  tile_.resize(kMaxDots);
  cand_begin_.resize(kMaxDots + 1);
  cand_ref_.resize(kMaxDots * kMaxCandidates);
  cand_disp_.resize(kMaxDots * kMaxCandidates);
  cand_bin_.resize(kMaxDots * kMaxCandidates);
  cand_hist_ = AlignedBuffer<std::uint8_t>(tiles * kBins);  // zero-filled
  chosen_hist_ = AlignedBuffer<std::uint8_t>(tiles * kBins);
  chosen_count_.assign(tiles, 0);
  tile_count_.assign(tiles + 1, 0);
  tile_items_.resize(kMaxDots);
  disp_.resize(kMaxDots);
  var_.resize(kMaxDots);
  inv_var_.resize(kMaxDots);
  refined_.resize(kMaxDots);
  refined_var_.resize(kMaxDots);
  choice_.resize(kMaxDots);
  support_.resize(kMaxDots);
  final_.resize(kMaxDots);
  agree_.resize(kMaxDots);
  voters_.resize(kMaxDots);
  outcome_.resize(kMaxDots);
  owner_.resize(std::max<std::size_t>(n_ref, 1));
}

// The steps are always_inline: decode() is cloned for x86-64-v3 and the
// baseline, and a function inlined into it is compiled in each clone (one
// called from it would be compiled for the baseline only).
#define SPARSEFACE_DECODE_STEP inline __attribute__((always_inline))

SPARSEFACE_X86_64_V3_CLONE Status SpeckleDecoder::decode(const IrFrame& frame, SparseFrame& out, DecodeStats* stats) {
  DecodeStats st;
  out.count = 0;
  out.frame_flags = 0;
  const auto reject = [&](ErrorCode code, const char* message) -> Status {
    ++frames_rejected_;
    n_dots_ = 0;
    out.count = 0;
    seal(out);
    if (stats != nullptr) *stats = {};
    return Error{code, message};
  };
  if (!usable_) return reject(ErrorCode::kInvalidArgument, "speckle decoder: unusable reference pattern");
  const IrFrameCheck header = check(frame);
  if (header != IrFrameCheck::kOk) return reject(ErrorCode::kCorrupt, to_string(header));
  if (frame.width != reference_.config.camera.width || frame.height != reference_.config.camera.height) {
    return reject(ErrorCode::kInvalidArgument, "speckle decoder: frame size differs from the calibration");
  }
  out.sequence_number = frame.sequence_number;
  out.capture_time_ns = frame.capture_time_ns;
  out.sensor_id = frame.sensor_id;

  detect_dots(frame);
  st.detected = static_cast<std::uint32_t>(n_dots_);
  collect_candidates();
  vote_on_candidates();
  check_consistency(st);
  sort_decoded_by_tile();
  grow_at_edges(st);
  refine_disparities();
  const std::uint32_t count = emit_points(out, st);
  st.decoded = count;
  out.count = count;
  seal(out);
  if (stats != nullptr) *stats = st;
  return ok_status();
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::detect_dots(const IrFrame& frame) {
  // 1. Dots.
  const std::size_t n = detector_.detect(frame, std::span<DetectedDot>(dots_.data(), kMaxDots));
  n_dots_ = n;
  const DetectedDot* dots = dots_.data();

  // Tiles of kTile px (with a border of empty tiles, so that every 3 x 3
  // look-up is inside): the voters of a dot are the dots in its tile and the
  // eight around it. Each tile keeps a histogram of its dots' candidate
  // disparities (bins of bin_width_ px), each candidate counted in its bin
  // and the two beside it, so that the votes for a bin (candidates within
  // one bin of it) are one entry per tile: branch-free sums of nine bytes.
  // No entry exceeds 255: it counts at most the tile's candidates, 8 for
  // each of at most 16 dots (strict 3 x 3 maxima are never adjacent).
  const float inv_tile = 1.0f / static_cast<float>(kTile);
  const std::uint32_t stride = tiles_x_ + 2;
  const auto max_row_px = static_cast<std::int32_t>(reference_.config.camera.height) - 1;
  for (std::size_t i = 0; i < n; ++i) {
    // u, v >= 2 (the detector's margin): truncation is floor.
    const auto tx = static_cast<std::uint32_t>(dots[i].u * inv_tile);
    const auto ty = static_cast<std::uint32_t>(dots[i].v * inv_tile);
    const std::uint32_t t = (std::min(ty, tiles_y_ - 1) + 1) * stride + std::min(tx, tiles_x_ - 1) + 1;
    tile_[i] = t;
    {  // the reference rows' bucket entries that step 2 starts from (cold as well)
      const auto coarse =
          static_cast<std::uint32_t>(std::clamp((dots[i].u - max_disparity_) * kRefBucketScale, 0.0f, kRefBucketMax));
      const std::int32_t r0 = std::max(static_cast<std::int32_t>(dots[i].v - 0.5f), 0);
      const std::int32_t r1 = std::min(static_cast<std::int32_t>(dots[i].v + 1.5f), max_row_px);
      for (std::int32_t r = r0; r <= r1; ++r) {
        __builtin_prefetch(ref_bucket_.data() + static_cast<std::size_t>(r) * kRefBuckets + coarse);
      }
    }
    // The histograms are far too large to stay cached between frames (and the
    // simulator ran in between): start the misses of the 3 x 3 tiles that the
    // votes below will read (one 64-byte line per tile), many in flight at once.
    for (const std::uint8_t* hist : {cand_hist_.data(), chosen_hist_.data()}) {
      for (std::ptrdiff_t r = -1; r <= 1; ++r) {
        const std::uint8_t* p = hist + (static_cast<std::ptrdiff_t>(t) + r * stride) * kBins;
        __builtin_prefetch(p - kBins, 1);
        __builtin_prefetch(p, 1);
        __builtin_prefetch(p + kBins, 1);
      }
    }
  }
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::collect_candidates() {
  // 2. Candidates along the row.
  const std::size_t n = n_dots_;
  const DetectedDot* const dots = dots_.data();
  const float row_tol_min = options_.row_tolerance_px;
  const float c_noise = options_.centroid_noise_factor, ref_sigma = options_.reference_sigma_px;
  const auto max_row = static_cast<std::int32_t>(reference_.config.camera.height) - 1;
  const float inv_bin = 1.0f / bin_width_;
  std::uint8_t* const cand_hist = cand_hist_.data();
  std::uint32_t n_cand = 0;
  // The tables as local pointers: the histogram's byte stores may alias
  // anything, so member vectors' data pointers would be reloaded from `this`
  // after each one (they were, in every iteration of the loop below).
  const float* const ref_u = ref_u_.data();
  const float* const ref_v = ref_v_.data();
  const float* const ref_inv_z0 = ref_inv_z0_.data();
  const std::uint32_t* const ref_bucket = ref_bucket_.data();
  const std::uint32_t* const row_begin = row_begin_.data();
  const std::uint32_t* const dot_tile = tile_.data();
  std::uint32_t* const cand_begin = cand_begin_.data();
  std::uint32_t* const cand_ref = cand_ref_.data();
  float* const cand_disp = cand_disp_.data();
  std::uint8_t* const cand_bin = cand_bin_.data();
  const float min_disparity = min_disparity_, max_disparity = max_disparity_;
  // Also cold: the reference rows. A dot kLookahead ahead gets its first
  // reference dots prefetched (its bucket entries were prefetched with the tiles).
  constexpr std::size_t kLookahead = 8;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + kLookahead < n) {
      const DetectedDot& a = dots[i + kLookahead];
      const auto coarse_a =
          static_cast<std::uint32_t>(std::clamp((a.u - max_disparity) * kRefBucketScale, 0.0f, kRefBucketMax));
      const std::int32_t ra0 = std::max(static_cast<std::int32_t>(a.v - 0.5f), 0);
      const std::int32_t ra1 = std::min(static_cast<std::int32_t>(a.v + 1.5f), max_row);
      for (std::int32_t r = ra0; r <= ra1; ++r) {
        const std::uint32_t j = ref_bucket[static_cast<std::size_t>(r) * kRefBuckets + coarse_a];
        __builtin_prefetch(ref_u + j);
        __builtin_prefetch(ref_v + j);
      }
    }
    cand_begin[i] = n_cand;
    const float u = dots[i].u, v = dots[i].v;
    const float u_lo = u - max_disparity, u_hi = u - min_disparity;
    // Row tolerance: the option, or 3.5 sigma of a weak dot's row and the reference's, at most 1 px.
    const float snr = dots[i].noise > 0.0f ? std::max(dots[i].amplitude / dots[i].noise, 1.0f) : 1e3f;
    const float row_tol = std::min(std::max(row_tol_min, 3.5f * (c_noise / snr + ref_sigma)), 1.0f);
    const std::int32_t r0 = std::max(static_cast<std::int32_t>(v - row_tol + 0.5f), 0);
    const std::int32_t r1 = std::min(static_cast<std::int32_t>(v + row_tol + 0.5f), max_row);
    const std::uint32_t limit = n_cand + static_cast<std::uint32_t>(kMaxCandidates);
    std::uint8_t* const hist = cand_hist + static_cast<std::size_t>(dot_tile[i]) * kBins;
    const auto coarse = static_cast<std::uint32_t>(std::clamp(u_lo * kRefBucketScale, 0.0f, kRefBucketMax));
    for (std::int32_t r = r0; r <= r1; ++r) {
      const std::uint32_t e = row_begin[static_cast<std::size_t>(r) + 1];
      std::uint32_t j = ref_bucket[static_cast<std::size_t>(r) * kRefBuckets + coarse];
      while (j < e && ref_u[j] < u_lo) ++j;
      for (; j < e && ref_u[j] <= u_hi && n_cand < limit; ++j) {
        // Branch-free: the slot is written either way and kept only if the
        // row matches (which it does about as often as not: no pattern for
        // the branch predictor between frames).
        const std::uint32_t keep = std::fabs(ref_v[j] - v) <= row_tol ? 1u : 0u;
        const float d = u - ref_u[j];
        cand_ref[n_cand] = j;
        cand_disp[n_cand] = d;
        const float fbin = std::clamp((d - min_disparity) * inv_bin, 0.0f, static_cast<float>(kBins - 3));
        const std::uint32_t bin = 1 + static_cast<std::uint32_t>(fbin);
        cand_bin[n_cand] = static_cast<std::uint8_t>(bin);
        hist[bin - 1] = static_cast<std::uint8_t>(hist[bin - 1] + keep);  // the bin and the two beside it
        hist[bin] = static_cast<std::uint8_t>(hist[bin] + keep);
        hist[bin + 1] = static_cast<std::uint8_t>(hist[bin + 1] + keep);
        __builtin_prefetch(ref_inv_z0 + j);  // read at steps 5 and 6 for the chosen one
        n_cand += keep;
      }
    }
  }
  cand_begin[n] = n_cand;
}

// Sum over the 3 x 3 tiles around `tile` of bins [bin - 1, bin + 1]: one
// entry per tile, the histograms hold each candidate in three bins.
SPARSEFACE_DECODE_STEP std::uint32_t SpeckleDecoder::votes(const std::uint8_t* hist, std::uint32_t tile,
                                                           std::uint32_t bin, std::ptrdiff_t row) {
  const std::ptrdiff_t rows[3] = {-row, 0, row};
  const std::uint8_t* h = hist + static_cast<std::size_t>(tile) * kBins + bin;
  std::uint32_t s = 0;
  for (const std::ptrdiff_t r : rows) {
    const std::uint8_t* q = h + r;
    s += static_cast<std::uint32_t>(q[-static_cast<std::ptrdiff_t>(kBins)]) + q[0] + q[kBins];
  }
  return s;
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::vote_on_candidates() {
  // 3. Votes: support of each candidate from the neighbours' candidates
  // (minus the dot's own candidates in the window).
  const std::size_t n = n_dots_;
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(tiles_x_ + 2) * kBins;
  // The tables as local pointers (see step 2).
  const std::uint8_t* const cand_hist = cand_hist_.data();
  const std::uint32_t* const dot_tile = tile_.data();
  const std::uint32_t* const cand_begin = cand_begin_.data();
  const std::uint32_t* const cand_ref = cand_ref_.data();
  const std::uint8_t* const cand_bin = cand_bin_.data();
  std::int32_t* const choice = choice_.data();
  std::uint16_t* const support = support_.data();
  std::int32_t* const owner = owner_.data();
  for (std::size_t i = 0; i < n; ++i) {
    std::int32_t best = -1;
    std::uint32_t s1 = 0, s2 = 0;
    const std::uint32_t c0 = cand_begin[i], c1 = cand_begin[i + 1];
    for (std::uint32_t c = c0; c < c1; ++c) {
      std::uint32_t own = 0;
      for (std::uint32_t c2 = c0; c2 < c1; ++c2) {
        own += static_cast<std::uint32_t>(std::abs(static_cast<int>(cand_bin[c2]) - cand_bin[c]) <= 1);
      }
      const std::uint32_t s = votes(cand_hist, dot_tile[i], cand_bin[c], row) - own;
      if (best < 0 || s > s1) {
        s2 = best < 0 ? 0 : s1;
        s1 = s;
        best = static_cast<std::int32_t>(c);
      } else if (s > s2) {
        s2 = s;
      }
    }
    const bool accepted = best >= 0 && s1 >= options_.min_support && s1 > s2;
    choice[i] = accepted ? best : -1;
    support[i] = static_cast<std::uint16_t>(std::min<std::uint32_t>(s1, 0xffffu));
  }
  // A reference dot goes to one detection: the better supported.
  const std::size_t n_ref = ref_u_.size();
  std::fill(owner_.begin(), owner_.begin() + static_cast<std::ptrdiff_t>(n_ref), -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (choice[i] < 0) continue;
    const std::uint32_t j = cand_ref[static_cast<std::size_t>(choice[i])];
    const std::int32_t o = owner[j];
    if (o < 0) {
      owner[j] = static_cast<std::int32_t>(i);
    } else if (support[i] > support[static_cast<std::size_t>(o)]) {
      choice[static_cast<std::size_t>(o)] = -1;
      owner[j] = static_cast<std::int32_t>(i);
    } else {
      choice[i] = -1;
    }
  }
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::check_consistency(DecodeStats& st) {
  // 4. Consistency with the neighbours' choices: the same histograms for the
  // chosen disparities, and a count of the dots that chose, per tile.
  const std::size_t n = n_dots_;
  const std::uint32_t stride = tiles_x_ + 2;
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(stride) * kBins;
  // The tables and per-dot scratch as local pointers (see step 2): the byte
  // stores below (histograms, outcomes) would otherwise make GCC reload them.
  std::uint8_t* const cand_hist = cand_hist_.data();
  const std::uint32_t* const dot_tile = tile_.data();
  const std::uint32_t* const cand_begin = cand_begin_.data();
  const std::uint32_t* const cand_ref = cand_ref_.data();
  const std::uint8_t* const cand_bin = cand_bin_.data();
  const std::int32_t* const choice = choice_.data();
  std::int32_t* const final_of = final_.data();
  DotOutcome* const outcome = outcome_.data();
  std::int32_t* const owner = owner_.data();
  std::uint8_t* const chosen_hist = chosen_hist_.data();
  std::uint8_t* const chosen_count = chosen_count_.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (choice[i] < 0) continue;
    const std::uint32_t t = dot_tile[i];
    std::uint8_t* h = chosen_hist + static_cast<std::size_t>(t) * kBins + cand_bin[static_cast<std::size_t>(choice[i])];
    h[-1] = static_cast<std::uint8_t>(h[-1] + 1);  // the chosen bin and the two beside it, as above
    h[0] = static_cast<std::uint8_t>(h[0] + 1);
    h[1] = static_cast<std::uint8_t>(h[1] + 1);
    chosen_count[t] = static_cast<std::uint8_t>(chosen_count[t] + 1);
  }
  for (std::size_t i = 0; i < n; ++i) {
    final_of[i] = -1;
    outcome[i] = DotOutcome::kInconsistent;
    agree_[i] = 0;
    voters_[i] = 0;
    const std::uint32_t c0 = cand_begin[i], c1 = cand_begin[i + 1];
    if (c0 == c1) {
      ++st.out_of_range;
      outcome[i] = DotOutcome::kOutOfRange;
      continue;
    }
    const std::uint32_t t = dot_tile[i];
    const bool chose = choice[i] >= 0;
    const std::uint32_t own_bin = chose ? cand_bin[static_cast<std::size_t>(choice[i])] : 0;
    std::uint32_t voters = 0;
    for (std::ptrdiff_t r = -1; r <= 1; ++r) {
      const std::uint8_t* cc = chosen_count + static_cast<std::ptrdiff_t>(t) + r * static_cast<std::ptrdiff_t>(stride);
      voters += static_cast<std::uint32_t>(cc[-1]) + cc[0] + cc[1];
    }
    voters -= chose ? 1u : 0u;
    std::int32_t best = -1;
    std::uint32_t a1 = 0, a2 = 0;
    for (std::uint32_t c = c0; c < c1; ++c) {
      const std::uint32_t bin = cand_bin[c];
      const std::uint32_t own = chose && (own_bin + 1 >= bin) && (own_bin <= bin + 1) ? 1u : 0u;
      const std::uint32_t a = votes(chosen_hist, t, bin, row) - own;
      if (best < 0 || a > a1) {
        a2 = best < 0 ? 0 : a1;
        a1 = a;
        best = static_cast<std::int32_t>(c);
      } else if (a > a2) {
        a2 = a;
      }
    }
    const bool enough = a1 >= options_.min_agree || (a1 >= options_.min_support && 2 * a1 >= voters);
    if (enough && a1 > a2) {
      final_of[i] = best;
      agree_[i] = static_cast<std::uint16_t>(std::min<std::uint32_t>(a1, 0xffffu));
      voters_[i] = static_cast<std::uint16_t>(std::min<std::uint32_t>(voters, 0xffffu));
    } else if (enough) {
      ++st.ambiguous;
      outcome[i] = DotOutcome::kAmbiguous;
    } else {
      ++st.inconsistent;
      outcome[i] = DotOutcome::kInconsistent;
    }
  }
  // Leave the histograms empty for the next frame: a dot's candidates went
  // only into its own tile's bins, so its tile's line (kBins bytes) is
  // cleared whole, a fixed-size store per dot (a loop over the candidates'
  // bins had a trip count the branch predictor could not know).
  static_assert(kBins == 64, "one 64-byte line per tile and histogram");
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t at = static_cast<std::size_t>(dot_tile[i]) * kBins;
    std::memset(cand_hist + at, 0, kBins);
    std::memset(chosen_hist + at, 0, kBins);
    chosen_count[dot_tile[i]] = 0;
  }
  const std::size_t n_ref = ref_u_.size();
  std::fill(owner_.begin(), owner_.begin() + static_cast<std::ptrdiff_t>(n_ref), -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (final_of[i] < 0) continue;
    const std::uint32_t j = cand_ref[static_cast<std::size_t>(final_of[i])];
    const std::int32_t o = owner[j];
    if (o < 0) {
      owner[j] = static_cast<std::int32_t>(i);
    } else if (agree_[i] > agree_[static_cast<std::size_t>(o)]) {
      final_of[static_cast<std::size_t>(o)] = -1;
      owner[j] = static_cast<std::int32_t>(i);
      ++st.ambiguous;
      outcome[static_cast<std::size_t>(o)] = DotOutcome::kAmbiguous;
    } else {
      final_of[i] = -1;
      ++st.ambiguous;
      outcome[i] = DotOutcome::kAmbiguous;
    }
  }
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::sort_decoded_by_tile() {
  // Counting sort of the decoded dots by tile (tile_count_ is then each
  // tile's start): the neighbour lists of steps 4b and 5.
  const std::size_t n = n_dots_;
  const std::uint32_t* const dot_tile = tile_.data();
  const std::int32_t* const final_of = final_.data();
  std::uint32_t* const tile_count = tile_count_.data();
  std::uint32_t* const tile_items = tile_items_.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (final_of[i] >= 0) ++tile_count[dot_tile[i] + 1];
  }
  const std::size_t n_tiles = static_cast<std::size_t>(tiles_x_ + 2) * (tiles_y_ + 2);
  std::partial_sum(tile_count, tile_count + n_tiles + 1, tile_count);
  for (std::size_t i = 0; i < n; ++i) {
    if (final_of[i] >= 0) tile_items[tile_count[dot_tile[i]]++] = static_cast<std::uint32_t>(i);
  }
  for (std::size_t t = n_tiles; t > 0; --t) tile_count[t] = tile_count[t - 1];
  tile_count[0] = 0;
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::grow_at_edges(DecodeStats& st) {
  // 4b. Growth at the edges of the decoded surface: a dot at the face's
  // silhouette or beside a depth step has too few voters on its side for
  // step 4 (most of the bright dots missed at near distances).
  // It takes the candidate that min_grow decoded neighbours in the 3 x 3
  // tiles agree with, closely (grow_tolerance_px plus grow_slope per px of
  // distance: a surface's disparity changes by about 1 px over 12 px where it
  // is turned 45 degrees at 300 mm), when no other candidate of it has any
  // such neighbour and its reference dot is free. One pass: grown dots do not
  // seed further growth, so nothing spreads far from what step 4 decoded.
  // One agreeing neighbour is enough (min_grow 1) on a face: growth leaves
  // fewer dots inconsistent without more outliers (bench/README.md, "Choice
  // of the decoder's limits"). The risk it takes: a
  // dot of another surface beside a depth step (a wall next to the face) whose
  // own candidate has no decoded neighbour may take the face's disparity, a
  // point at the face's depth on the wall's pixel. Grown dots are neighbours
  // neither here nor in step 5 (the neighbour lists are sorted before this).
  if (options_.min_grow == 0) return;
  const std::size_t n = n_dots_;
  const std::uint32_t stride = tiles_x_ + 2;
  const DetectedDot* const dots = dots_.data();
  const std::uint32_t* const dot_tile = tile_.data();
  const std::uint32_t* const cand_begin = cand_begin_.data();
  const std::uint32_t* const cand_ref = cand_ref_.data();
  const float* const cand_disp = cand_disp_.data();
  const std::uint32_t* const tile_count = tile_count_.data();
  const std::uint32_t* const tile_items = tile_items_.data();
  std::int32_t* const final_of = final_.data();
  const DotOutcome* const outcome = outcome_.data();
  std::int32_t* const owner = owner_.data();
  const float tol0 = options_.grow_tolerance_px, slope = options_.grow_slope;
  for (std::size_t i = 0; i < n; ++i) {
    if (final_of[i] >= 0 || outcome[i] != DotOutcome::kInconsistent) continue;
    const std::uint32_t c0 = cand_begin[i], c1 = cand_begin[i + 1];
    const std::uint32_t t0 = dot_tile[i];
    std::int32_t best = -1;
    std::uint32_t best_agree = 0, others = 0, neighbours = 0;
    for (std::uint32_t c = c0; c < c1; ++c) {
      const bool free = owner[cand_ref[c]] < 0;
      const float dc = cand_disp[c];
      std::uint32_t agree = 0;
      neighbours = 0;
      for (std::int32_t r = -1; r <= 1; ++r) {
        const std::size_t row =
            static_cast<std::size_t>(static_cast<std::int64_t>(t0) + r * static_cast<std::int64_t>(stride));
        for (std::uint32_t q = tile_count[row - 1]; q < tile_count[row + 2]; ++q) {
          const std::uint32_t k = tile_items[q];
          const float du = dots[k].u - dots[i].u, dv = dots[k].v - dots[i].v;
          const float tol = tol0 + slope * std::sqrt(du * du + dv * dv);
          agree += std::fabs(cand_disp[static_cast<std::size_t>(final_of[k])] - dc) <= tol ? 1u : 0u;
          ++neighbours;
        }
      }
      if (agree == 0) continue;
      if (free && best < 0) {
        best = static_cast<std::int32_t>(c);
        best_agree = agree;
      } else {
        ++others;  // a second candidate with support (or the first one's reference dot is taken): ambiguous
      }
    }
    if (best < 0 || others > 0 || best_agree < options_.min_grow) continue;
    final_of[i] = best;
    owner[cand_ref[static_cast<std::size_t>(best)]] = static_cast<std::int32_t>(i);
    agree_[i] = static_cast<std::uint16_t>(best_agree);
    voters_[i] = static_cast<std::uint16_t>(std::min<std::uint32_t>(neighbours, 0xffffu));
    --st.inconsistent;
    ++st.grown;
  }
}

SPARSEFACE_DECODE_STEP void SpeckleDecoder::refine_disparities() {
  // 5. Precision and refinement. A dot's disparity variance is its
  // centroid's (c / SNR)^2 plus the reference's; where the depth that gives is
  // worse than refine_sigma_z_mm, the disparity is fused (inverse variance)
  // with a weighted quadratic fitted to the decoded neighbours in the 3 x 3
  // tiles around it (then the 5 x 5, for a dot still too uncertain) that agree
  // within 2 bins (capture/decode/local_surface_fit.h;
  // its variance inflated by its residual chi^2; a dot more than 3 sigma from
  // the surface keeps its own value). Points whose depth sigma stays above
  // max_sigma_z_mm are not output (counted inconsistent, outcome uncertain).
  const std::size_t n = n_dots_;
  const std::uint32_t stride = tiles_x_ + 2;
  const DetectedDot* const dots = dots_.data();
  const std::uint32_t* const dot_tile = tile_.data();
  const std::uint32_t* const cand_ref = cand_ref_.data();
  const float* const cand_disp = cand_disp_.data();
  const float* const ref_inv_z0 = ref_inv_z0_.data();
  const std::uint32_t* const tile_count = tile_count_.data();
  const std::uint32_t* const tile_items = tile_items_.data();
  const std::int32_t* const final_of = final_.data();
  const float c_noise = options_.centroid_noise_factor;
  const float ref_var = options_.reference_sigma_px * options_.reference_sigma_px;
  const float inv_fb = inv_fb_;
  for (std::size_t i = 0; i < n; ++i) {
    if (final_of[i] < 0) continue;
    const auto c = static_cast<std::size_t>(final_of[i]);
    disp_[i] = cand_disp[c];
    const float snr = dots[i].noise > 0.0f ? std::max(dots[i].amplitude / dots[i].noise, 1.0f) : 1e3f;
    var_[i] = (c_noise / snr) * (c_noise / snr) + ref_var;
    inv_var_[i] = 1.0f / var_[i];  // the fit's weights: one division per dot, not per use
  }
  const float refine_var_z = options_.refine_sigma_z_mm * options_.refine_sigma_z_mm;
  const float max_var_z = options_.max_sigma_z_mm * options_.max_sigma_z_mm;
  const float max_own_var_z = options_.max_own_sigma_z_mm * options_.max_own_sigma_z_mm;
  std::uint32_t wide_tries = 0;
  const float agree_px = 2.0f * bin_width_;
  const float inv_taper2 = 1.0f / (options_.refine_radius_px * options_.refine_radius_px);
  // Fuses dot i's disparity with a quadratic through its agreeing decoded
  // neighbours within `reach` tiles; false (refined_ left as is) when the fit
  // fails or the dot is more than 3 sigma off the surface (it keeps its own
  // value). always_inline: a lambda is not cloned with decode() for x86-64-v3.
  const auto refine_dot = [&](std::size_t i, std::uint32_t reach) __attribute__((always_inline)) {
    const float u = dots[i].u, v = dots[i].v, d = disp_[i];
    LocalSurfaceFit fit(options_.refine_radius_px);
    const std::uint32_t t0 = dot_tile[i];
    const std::uint32_t tx = t0 % stride, ty0 = t0 / stride;
    const std::uint32_t tx_lo = tx >= reach ? tx - reach : 0, tx_hi = std::min(tx + reach, stride - 1);
    const std::uint32_t ty_lo = ty0 >= reach ? ty0 - reach : 0, ty_hi = std::min(ty0 + reach, tiles_y_ + 1);
    for (std::uint32_t ty = ty_lo; ty <= ty_hi; ++ty) {
      // Tiles tx_lo..tx_hi of a row are contiguous in the sorted order.
      const std::uint32_t q0 = tile_count[ty * stride + tx_lo], q1 = tile_count[ty * stride + tx_hi + 1];
      for (std::uint32_t q = q0; q < q1; ++q) {
        const std::uint32_t k = tile_items[q];
        const float du = dots[k].u - u, dv = dots[k].v - v, dd = disp_[k] - d;
        if (k == i || !(std::fabs(dd) <= agree_px)) continue;
        // Inverse variance, tapered with distance (the quadratic is a local model).
        const float taper = 1.0f / (1.0f + (du * du + dv * dv) * inv_taper2);
        fit.add(du, dv, dd, inv_var_[k], taper);
      }
    }
    const LocalSurfaceFit::Prediction prediction = fit.predict();
    if (!prediction.ok) return false;
    const float a = prediction.value;  // the surface's offset from d at the dot
    const float pred_var = prediction.variance;
    const float own = var_[i];
    if (a * a > 9.0f * (own + pred_var)) return false;
    const float wsum = 1.0f / own + 1.0f / pred_var;
    refined_[i] = d + (a / pred_var) / wsum;
    refined_var_[i] = 1.0f / wsum;
    return true;
  };
  for (std::size_t i = 0; i < n; ++i) {
    refined_[i] = disp_[i];
    refined_var_[i] = var_[i];
    if (final_of[i] < 0) continue;
    const float inv_z = ref_inv_z0[cand_ref[static_cast<std::size_t>(final_of[i])]] + dots[i].u * inv_fb;
    // sigma_Z = Z^2 / (f B) sigma_d
    const float dz_dd = inv_fb / (inv_z * inv_z);
    if (var_[i] * dz_dd * dz_dd <= refine_var_z) continue;
    // The 3 x 3 tiles first; a dot still too uncertain for the output after
    // them (far and dim dots) tries the 5 x 5,
    // whose more numerous neighbours predict it better, at a little more risk
    // of curvature bias (the quadratic's chi^2 inflation guards it).
    // (A 3 x 3 fit may also fail outright: fewer than 8 agreeing neighbours.)
    // refined_ and refined_var_ keep the dot's own values where the fit fails.
    (void)refine_dot(i, refine_tiles_);
    if (wide_tiles_ <= refine_tiles_) continue;
    // Not for a dot already good enough, nor for one step 6 drops for its own sigma anyway.
    if (refined_var_[i] * dz_dd * dz_dd <= max_var_z || var_[i] * dz_dd * dz_dd > max_own_var_z) continue;
    // Bounded: a far wall behind the face can make most of a frame's dots
    // uncertain, and unbounded second tries cost it milliseconds; a face at
    // the far end needs far fewer than the bound (bench/README.md, "Choice of
    // the decoder's limits").
    if (wide_tries == options_.max_wide_refinements) continue;
    ++wide_tries;
    const float kept = refined_[i], kept_var = refined_var_[i];
    refined_[i] = disp_[i];
    refined_var_[i] = var_[i];
    if (!refine_dot(i, wide_tiles_) || refined_var_[i] > kept_var) {
      refined_[i] = kept;
      refined_var_[i] = kept_var;
    }
  }
}

SPARSEFACE_DECODE_STEP std::uint32_t SpeckleDecoder::emit_points(SparseFrame& out, DecodeStats& st) {
  // 6. Points.
  const std::size_t n = n_dots_;
  const DetectedDot* const dots = dots_.data();
  const std::uint32_t* const cand_ref = cand_ref_.data();
  const float* const cand_disp = cand_disp_.data();
  const float* const ref_inv_z0 = ref_inv_z0_.data();
  const std::int32_t* const final_of = final_.data();
  DotOutcome* const outcome = outcome_.data();
  std::uint32_t* const tile_count = tile_count_.data();
  const float inv_fb = inv_fb_;
  const float max_var_z = options_.max_sigma_z_mm * options_.max_sigma_z_mm;
  const float max_own_var_z = options_.max_own_sigma_z_mm * options_.max_own_sigma_z_mm;
  const float full_votes = options_.full_confidence_votes;
  std::uint32_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (final_of[i] < 0) continue;
    const auto c = static_cast<std::size_t>(final_of[i]);
    const float u_ref = dots[i].u - cand_disp[c];  // the reference dot's u
    const float inv_z = (ref_inv_z0[cand_ref[c]] + u_ref * inv_fb) + refined_[i] * inv_fb;
    const float z = 1.0f / inv_z;
    if (!(z >= min_depth_ * 0.999f && z <= max_depth_ * 1.001f)) {
      ++st.out_of_range;
      outcome[i] = DotOutcome::kOutOfRange;
      continue;
    }
    const float dz_dd = z * z * inv_fb;
    const float var_z = refined_var_[i] * dz_dd * dz_dd;
    const float own_var_z = var_[i] * dz_dd * dz_dd;
    if (var_z > max_var_z || own_var_z > max_own_var_z || count >= kSparseFrameCapacity) {
      ++st.inconsistent;  // too uncertain (or no room): counted, not decoded
      outcome[i] = DotOutcome::kUncertain;
      continue;
    }
    out.xyz[count][0] = (dots[i].u - cx_) / f_ * z;
    out.xyz[count][1] = (dots[i].v - cy_) / f_ * z;
    out.xyz[count][2] = z;
    out.point_flags[count] = 0;
    const float a = agree_[i];
    const float vote_factor = std::min(1.0f, a / full_votes);
    const float share = a / std::max(1.0f, static_cast<float>(voters_[i]));
    const float precision = std::clamp(1.0f - std::sqrt(var_z / max_var_z), 0.0f, 1.0f);
    const float conf = 255.0f * vote_factor * share * (0.25f + 0.75f * precision);
    out.confidence[count] = static_cast<std::uint8_t>(std::clamp(conf + 0.5f, 1.0f, 255.0f));
    outcome[i] = DotOutcome::kDecoded;
    ++count;
  }
  const std::size_t n_tiles = static_cast<std::size_t>(tiles_x_ + 2) * (tiles_y_ + 2);
  std::fill(tile_count, tile_count + n_tiles + 1, 0u);  // for the next frame's counting sort
  return count;
}

#undef SPARSEFACE_DECODE_STEP

}  // namespace sparseface
