// Why visible dots went undecoded, for `sparseface eval sensor`: each visible
// dot of the truth that no decoded point lies on (within 1 px) is either
// undetected (split by its signal: a dim dot at a grazing angle is under the
// noise) or detected and then rejected, by the decoder's outcome for it
// (capture/decode/speckle_decoder.h, DotOutcome). OpenCV's matchers are
// sampled at the true dot positions, so they never miss a dot this way; these
// counts say what our decoded share leaves out and why.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "capture/decode/speckle_decoder.h"
#include "capture/sim/structured_light_simulator.h"
#include "frames/sparse_frame.h"

namespace sparseface::eval {

struct MissedDots {
  static constexpr double kDimElectrons = 400.0;  // a dot's whole signal; ~3 sigma over the ambient's noise at its peak
  std::uint64_t undetected_dim = 0, undetected_bright = 0;
  std::uint64_t ambiguous = 0, out_of_range = 0, inconsistent = 0, uncertain = 0;
  std::uint64_t total() const {
    return undetected_dim + undetected_bright + ambiguous + out_of_range + inconsistent + uncertain;
  }
};

// Adds one frame's missed dots. `camera` projects the decoded points back to pixels.
void count_missed_dots(const SimTruth& truth, const SparseFrame& decoded, std::span<const DetectedDot> detections,
                       std::span<const DotOutcome> outcomes, const CameraIntrinsics& camera, MissedDots& missed);

}  // namespace sparseface::eval
