// The unlock protocol's scans (PROTOCOLS.md, "Unlock"): what a person does
// at enrolment and at each later attempt, as recognition entries.
//
// Enrolment (this project's documented procedure): three bursts, neutral,
// looking at the sensor, then turned about 15 degrees to the right and to
// the left, as a phone's enrolment asks the head to move; each burst gives
// one template, so a person has three.
// An attempt: a random named expression (neutral included) at intensity
// U[0.3, 1], yaw U[-20, 20], pitch U[-15, 15] and roll U[-10, 10] degrees,
// drawn from the generator of P = 3 of scan kUnlockAttemptScan0 + attempt.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/recognition_sets.h"

namespace sparseface {

inline constexpr std::uint32_t kEnrolmentBursts = 3;
inline constexpr std::uint32_t kUnlockAttemptScan0 = 100;  // scans below are enrolment's

std::vector<RecognitionEntry> unlock_enrolment_entries(std::uint64_t identity_seed);
RecognitionEntry unlock_attempt_entry(std::uint64_t identity_seed, std::uint32_t attempt);

}  // namespace sparseface
