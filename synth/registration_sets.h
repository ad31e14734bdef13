// The registration sets of PROTOCOLS.md (the paper's Tables 2 and 3) and the
// protocol's 6-frame sequences, one identity at a time.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "synth/poses.h"
#include "synth/synthesizer.h"

namespace sparseface {

enum class RegistrationSet : std::uint8_t { kStandard, kDifficult };
std::string_view to_string(RegistrationSet set);
std::optional<RegistrationSet> parse_registration_set(std::string_view name);

struct RegistrationProtocol {
  PoseRanges poses;               // standard set and sequences
  DifficultPoseRanges difficult;  // difficult set
  std::uint32_t frames = 6;       // sequence length
};

// Test-set seed ranges of the protocol.
inline constexpr std::uint64_t kStandardSetFirstIdentity = 1'000'000;
inline constexpr std::uint64_t kDifficultSetFirstIdentity = 1'010'000;
inline constexpr std::uint32_t kRegistrationSetPairs = 4'000;
// Identity seed ranges.
inline constexpr std::uint64_t kTrainingFirstIdentity = 0;
inline constexpr std::uint64_t kValidationFirstIdentity = 100'000;
inline constexpr std::uint64_t kTestFirstIdentity = 1'000'000;

// The scan's expression for the registration sets and sequences (P = 1).
ScanSpec registration_scan_spec(const FaceSynthesizer& synth, std::uint64_t identity_seed, std::uint32_t scan = 0);

// Standard: source = frame 1 at a random pose, target = frame 0 (identity pose).
// Difficult: source = frame 1, target = frame 2, both at large poses.
Result<PairRecord> make_registration_pair(const FaceSynthesizer& synth, RegistrationSet set,
                                          std::uint64_t identity_seed, const RegistrationProtocol& protocol = {});

// Frame 0 at the identity pose, frames 1.. at random poses (P = 2, in frame order).
Result<SequenceRecord> make_protocol_sequence(const FaceSynthesizer& synth, std::uint64_t identity_seed,
                                              std::uint32_t scan = 0, const RegistrationProtocol& protocol = {});

}  // namespace sparseface
