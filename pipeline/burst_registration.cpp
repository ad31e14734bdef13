#include "pipeline/burst_registration.h"

#include <string>

namespace sparseface {

const char* to_string(BurstVerdict verdict) {
  switch (verdict) {
    case BurstVerdict::kFused: return "fused";
    case BurstVerdict::kTooFewTrusted: return "too few trusted registrations";
  }
  return "?";
}

BurstRegistration::BurstRegistration(FrameRegistration registration, BurstOptions options)
    : registration_(std::move(registration)), options_(options), fuser_(kMaxBurstFrames, options.fusion) {}

Result<BurstRegistration> BurstRegistration::create(std::unique_ptr<InferenceNetwork> network, BurstOptions options) {
  auto registration = FrameRegistration::create(std::move(network), options.registration);
  if (!registration) return registration.error();
  return BurstRegistration(std::move(registration).value(), options);
}

Result<BurstResult> BurstRegistration::run(std::span<const SparseFrame> frames, FusedCloud& cloud) {
  cloud.points.clear();
  cloud.frame.clear();
  cloud.flags.clear();
  if (frames.size() < 2 || frames.size() > kMaxBurstFrames)
    return Error{ErrorCode::kInvalidArgument,
                 "burst: " + std::to_string(frames.size()) + " frames (2.." + std::to_string(kMaxBurstFrames) + ")"};
  if (auto s = registration_.set_reference(frames[0]); !s.ok())
    return Error{s.error().code, "burst: reference: " + s.error().message};
  BurstResult result;
  result.frames = static_cast<std::uint32_t>(frames.size());
  result.registration[0].quality.score = 1.0;
  result.registration[0].quality.trusted = true;
  result.used[0] = true;
  std::array<const SparseFrame*, kMaxBurstFrames> fused_frames{};
  std::array<RigidTransform, kMaxBurstFrames> transforms{};
  std::size_t n = 0;
  fused_frames[n] = &frames[0];
  transforms[n++] = RigidTransform::identity();
  for (std::size_t k = 1; k < frames.size(); ++k) {
    auto r = registration_.register_frame(frames[k]);
    if (!r) return Error{r.error().code, "burst: frame " + std::to_string(k) + ": " + r.error().message};
    result.registration[k] = *r;
    if (r->quality.trusted) {
      ++result.trusted;
      result.used[k] = true;
      fused_frames[n] = &frames[k];
      transforms[n++] = r->transform;
    }
  }
  if (result.trusted < options_.min_trusted_frames) {
    result.verdict = BurstVerdict::kTooFewTrusted;
    return result;
  }
  if (auto s = fuser_.fuse(std::span(fused_frames.data(), n), std::span(transforms.data(), n), cloud); !s.ok())
    return s.error();
  result.verdict = BurstVerdict::kFused;
  return result;
}

}  // namespace sparseface
