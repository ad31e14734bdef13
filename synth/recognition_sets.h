// The recognition sets B, C and U of PROTOCOLS.md (modelled on Bosphorus,
// CASIA and UMBDB) and the recognition training set: gallery and probe
// lists whose entries say exactly how to make each scan.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "synth/poses.h"
#include "synth/registration_sets.h"
#include "synth/synthesizer.h"

namespace sparseface {

struct RecognitionEntry {
  std::uint32_t subject = 0;  // index of the identity within its set
  std::uint64_t identity_seed = 0;
  std::uint32_t scan = 0;  // j: 0 = the gallery scan, probes 1, 2, ...
  NamedExpression expression = NamedExpression::kNeutral;
  float intensity = 0.0f;  // in [0, 1]
  EulerDegrees base_pose;  // head pose of the reference frame
  OccluderKind occluder = OccluderKind::kNone;
};

struct RecognitionSet {
  std::string name;  // "B", "C", "U", "train", "validation"
  std::vector<RecognitionEntry> gallery;
  std::vector<RecognitionEntry> probes;
  std::uint32_t identities = 0;  // subjects, gallery or not
};

// "B", "C" or "U", per the protocol's table.
std::optional<RecognitionSet> make_recognition_set(std::string_view name);

// Training (or validation) identities with `scans` scans each: scan 0 neutral
// and frontal (the gallery), the rest with random expression, pose and, for
// one scan in five, an occluder. All draws from P = 3 of each scan.
RecognitionSet make_recognition_training_set(std::uint64_t first_identity, std::uint32_t identities,
                                             std::uint32_t scans, std::string name = "train");

// The scan an entry describes (expression, occluder with its jitter from P = 3).
ScanSpec recognition_scan_spec(const FaceSynthesizer& synth, const RecognitionEntry& entry);
HeadPose base_head_pose(const RecognitionEntry& entry);

// A burst: frame 0 at the entry's pose, frame k at a random protocol pose
// (P = 2, as a sequence) composed after it.
Result<SequenceRecord> make_recognition_sequence(const FaceSynthesizer& synth, const RecognitionEntry& entry,
                                                 const RegistrationProtocol& protocol = {});
// The high-quality scan (setting H): the dense scan at the entry's pose.
DenseScan make_recognition_dense_scan(const FaceSynthesizer& synth, const RecognitionEntry& entry);

}  // namespace sparseface
