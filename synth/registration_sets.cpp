#include "synth/registration_sets.h"

namespace sparseface {

std::string_view to_string(RegistrationSet set) { return set == RegistrationSet::kStandard ? "standard" : "difficult"; }

std::optional<RegistrationSet> parse_registration_set(std::string_view name) {
  if (name == "standard") return RegistrationSet::kStandard;
  if (name == "difficult") return RegistrationSet::kDifficult;
  return std::nullopt;
}

ScanSpec registration_scan_spec(const FaceSynthesizer& synth, std::uint64_t identity_seed, std::uint32_t scan) {
  ScanSpec spec;
  spec.identity_seed = identity_seed;
  spec.scan = scan;
  spec.expression = draw_registration_expression(synth.model(), synth.expression_modes(), identity_seed, scan);
  return spec;
}

Result<PairRecord> make_registration_pair(const FaceSynthesizer& synth, RegistrationSet set,
                                          std::uint64_t identity_seed, const RegistrationProtocol& protocol) {
  const PreparedScan scan = synth.prepare(registration_scan_spec(synth, identity_seed, 0));
  ProtocolRng poses(scan_seed(identity_seed, 0, static_cast<std::uint32_t>(Purpose::kPoses)));

  PairRecord pair;
  pair.identity_seed = identity_seed;
  pair.scan = 0;
  pair.source_index = 1;
  if (set == RegistrationSet::kStandard) {
    pair.target_index = 0;
    pair.source_pose = draw_pose(poses, protocol.poses);
    pair.target_pose = HeadPose{};
  } else {
    pair.target_index = 2;
    pair.source_pose = draw_difficult_pose(poses, protocol.difficult);
    pair.target_pose = draw_difficult_pose(poses, protocol.difficult);
  }
  pair.source = SparseFrame{};
  pair.target = SparseFrame{};
  if (Status s = synth.sparse_frame(synth.dense_scan(scan, pair.source_pose), identity_seed, 0, pair.source_index,
                                    pair.source);
      !s) {
    return s.error();
  }
  if (Status s = synth.sparse_frame(synth.dense_scan(scan, pair.target_pose), identity_seed, 0, pair.target_index,
                                    pair.target);
      !s) {
    return s.error();
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::uint32_t i = 0; i < pair.target.count; ++i) {
    sum += Eigen::Vector3d(pair.target.xyz[i][0], pair.target.xyz[i][1], pair.target.xyz[i][2]);
  }
  pair.centroid = pair.target.count ? Eigen::Vector3d(sum / pair.target.count) : sum;
  pair.truth = pair_truth(pair.source_pose, pair.target_pose, pair.centroid);
  return pair;
}

Result<SequenceRecord> make_protocol_sequence(const FaceSynthesizer& synth, std::uint64_t identity_seed,
                                              std::uint32_t scan, const RegistrationProtocol& protocol) {
  const PreparedScan prepared = synth.prepare(registration_scan_spec(synth, identity_seed, scan));
  ProtocolRng rng(scan_seed(identity_seed, scan, static_cast<std::uint32_t>(Purpose::kPoses)));
  std::vector<HeadPose> poses(protocol.frames);
  for (std::uint32_t k = 1; k < protocol.frames; ++k) poses[k] = draw_pose(rng, protocol.poses);
  return synth.sequence(prepared, poses);
}

}  // namespace sparseface
