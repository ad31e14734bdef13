#include "synth/unlock_sets.h"

#include "common/random.h"

namespace sparseface {

std::vector<RecognitionEntry> unlock_enrolment_entries(std::uint64_t identity_seed) {
  constexpr double kYaw[kEnrolmentBursts] = {0.0, 15.0, -15.0};
  std::vector<RecognitionEntry> out;
  for (std::uint32_t k = 0; k < kEnrolmentBursts; ++k) {
    RecognitionEntry e;
    e.identity_seed = identity_seed;
    e.scan = k;
    e.base_pose.yaw = kYaw[k];
    out.push_back(e);
  }
  return out;
}

RecognitionEntry unlock_attempt_entry(std::uint64_t identity_seed, std::uint32_t attempt) {
  RecognitionEntry e;
  e.identity_seed = identity_seed;
  e.scan = kUnlockAttemptScan0 + attempt;
  ProtocolRng rng(scan_seed(identity_seed, e.scan, static_cast<std::uint32_t>(Purpose::kVariation)));
  constexpr auto kExpressions = static_cast<std::uint64_t>(NamedExpression::kCount);
  e.expression = static_cast<NamedExpression>(rng.index(kExpressions));
  const double intensity = rng.uniform(0.3, 1.0);
  e.intensity = e.expression == NamedExpression::kNeutral ? 0.0f : static_cast<float>(intensity);
  e.base_pose.yaw = rng.uniform(-20.0, 20.0);
  e.base_pose.pitch = rng.uniform(-15.0, 15.0);
  e.base_pose.roll = rng.uniform(-10.0, 10.0);
  return e;
}

}  // namespace sparseface
