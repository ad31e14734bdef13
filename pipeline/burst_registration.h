// A whole burst (6 frames by default): frame 0 is the reference, every other
// frame is registered to it (frame_registration.h), frames whose
// registration is not trusted are left out, and the rest are fused and
// denoised (fusion.h). A burst with too few trusted frames is rejected
// rather than fused from garbage: the unlock attempt then fails with a
// reason instead of matching a smeared face.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "common/result.h"
#include "pipeline/frame_registration.h"
#include "pipeline/fusion.h"

namespace sparseface {

inline constexpr std::size_t kMaxBurstFrames = 8;

struct BurstOptions {
  FrameRegistrationOptions registration{};
  FusionOptions fusion{};
  // Registered frames (besides the reference) that must be trusted.
  std::uint32_t min_trusted_frames = 3;
};

enum class BurstVerdict : std::uint8_t {
  kFused,          // enough frames trusted; `cloud` holds the fused burst
  kTooFewTrusted,  // fewer than min_trusted_frames registrations trusted
};
const char* to_string(BurstVerdict verdict);

struct BurstResult {
  BurstVerdict verdict = BurstVerdict::kTooFewTrusted;
  std::uint32_t frames = 0;
  std::uint32_t trusted = 0;  // registered frames that passed the quality check
  std::array<FrameRegistrationResult, kMaxBurstFrames> registration{};  // [0] is the reference (identity)
  std::array<bool, kMaxBurstFrames> used{};                             // fused
};

class BurstRegistration {
 public:
  static Result<BurstRegistration> create(std::unique_ptr<InferenceNetwork> network, BurstOptions options = {});

  // frames[0] is the reference. Errors: fewer than 2 or more than
  // kMaxBurstFrames frames, a frame with no usable points, a network error.
  // A rejected burst is a result (verdict), not an error.
  Result<BurstResult> run(std::span<const SparseFrame> frames, FusedCloud& cloud);

  const BurstOptions& options() const { return options_; }

 private:
  BurstRegistration(FrameRegistration registration, BurstOptions options);

  FrameRegistration registration_;
  BurstOptions options_;
  Fuser fuser_;
};

}  // namespace sparseface
