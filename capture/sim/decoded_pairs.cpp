#include "capture/sim/decoded_pairs.h"

#include <vector>

#include "capture/dot_pattern.h"
#include "capture/sim/sensor_scene.h"
#include "synth/poses.h"

namespace sparseface {

std::uint64_t ir_frame_seed(std::uint64_t identity_seed, std::uint32_t scan, std::uint32_t frame) {
  return scan_seed(identity_seed, scan, static_cast<std::uint32_t>(Purpose::kSensorNoise)) +
         (static_cast<std::uint64_t>(frame) << 48);
}

DecodedPairMaker::DecodedPairMaker(const SensorConfig& config, StructuredLightSimulator sim, SpeckleDecoder decoder)
    : config_(config), sim_(std::move(sim)), decoder_(std::move(decoder)) {}

Result<std::unique_ptr<DecodedPairMaker>> DecodedPairMaker::create(const SensorConfig& config,
                                                                   std::uint32_t calibration_frames) {
  if (calibration_frames == 0) return Error{ErrorCode::kInvalidArgument, "decoded pairs: no calibration frames"};
  StructuredLightSimulator sim(config, make_dot_pattern(config));
  std::vector<IrFrame> plane(calibration_frames);  // ~2 MB each: heap
  ProtocolRng calibration_rng(scan_seed(0, 0, static_cast<std::uint32_t>(Purpose::kSensorNoise)));
  for (IrFrame& f : plane) {
    if (Status s = sim.render_plane(config.reference_distance_mm, calibration_rng, f); !s) return s.error();
  }
  auto reference = calibrate_reference(plane, config);
  if (!reference) return reference.error();
  SpeckleDecoder decoder(std::move(reference).value());
  return std::unique_ptr<DecodedPairMaker>(new DecodedPairMaker(config, std::move(sim), std::move(decoder)));
}

Status DecodedPairMaker::decode_posed(const RenderMesh& standard_mesh, const HeadPose& pose,
                                      std::uint64_t identity_seed, std::uint32_t frame, SparseFrame& out) {
  const RenderMesh scene = posed_mesh(standard_mesh, pose);
  ProtocolRng noise(ir_frame_seed(identity_seed, 0, frame));
  if (Status s = sim_.render(scene, noise, *ir_); !s) return s;
  ir_->sequence_number = frame;
  if (Status s = decoder_.decode(*ir_, out); !s) return s;
  ++frames_;
  points_ += out.count;
  return ok_status();
}

Result<PairRecord> DecodedPairMaker::make(const FaceSynthesizer& synth, RegistrationSet set,
                                          std::uint64_t identity_seed, const RegistrationProtocol& protocol) {
  // The sampled pair gives the poses (the same P = 2 draws); its frames are replaced.
  auto pair = make_registration_pair(synth, set, identity_seed, protocol);
  if (!pair) return pair.error();
  const RenderMesh mesh = synth.prepare(registration_scan_spec(synth, identity_seed, 0)).mesh;
  if (Status s = decode_posed(mesh, pair->source_pose, identity_seed, pair->source_index, pair->source); !s) {
    return s.error();
  }
  if (Status s = decode_posed(mesh, pair->target_pose, identity_seed, pair->target_index, pair->target); !s) {
    return s.error();
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::uint32_t i = 0; i < pair->target.count; ++i) {
    sum += Eigen::Vector3d(pair->target.xyz[i][0], pair->target.xyz[i][1], pair->target.xyz[i][2]);
  }
  pair->centroid = pair->target.count ? Eigen::Vector3d(sum / pair->target.count) : sum;
  pair->truth = pair_truth(pair->source_pose, pair->target_pose, pair->centroid);
  return pair;
}

}  // namespace sparseface
