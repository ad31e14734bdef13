// Registration pairs of decoded frames: the faces and head poses of
// make_registration_pair (synth/registration_sets.h), but each frame is an IR
// image from the structured-light simulator, decoded by the speckle decoder,
// instead of the protocol's sampled sparse frame (10% of the dense points
// moved by N(0, 2^2 mm), one per 3.75 mm cell). The truth is the same poses'
// transform about the decoded target's centroid, so `sparseface eval
// registration --frame-source decoded` measures registration on what the sensor
// would give, beside the paper's frames.
//
// The IR noise of frame k of scan j of identity s comes from the generator
// seeded with scan_seed(s, j, P = 4) + k * 2^48 (k = 0 is the sensor
// protocol's own frame of that scan; the identity occupies bits 24..47 up to
// seed 2^24, so the frames' streams never meet another scan's).
#pragma once

#include <cstdint>
#include <memory>

#include "capture/decode/speckle_decoder.h"
#include "frames/ir_frame.h"
#include "capture/sensor_config.h"
#include "capture/sim/structured_light_simulator.h"
#include "common/result.h"
#include "io/records.h"
#include "synth/registration_sets.h"

namespace sparseface {

std::uint64_t ir_frame_seed(std::uint64_t identity_seed, std::uint32_t scan, std::uint32_t frame);

class DecodedPairMaker {
 public:
  // Calibrates the decoder on `calibration_frames` renders of the reference
  // plane (the sensor protocol's calibration stream).
  static Result<std::unique_ptr<DecodedPairMaker>> create(const SensorConfig& config,
                                                          std::uint32_t calibration_frames = 8);

  // The pair of identity `identity_seed` of `set`, decoded. A frame that
  // decodes to no point is not an error here: the pair is returned and the
  // registration method decides (and fails).
  Result<PairRecord> make(const FaceSynthesizer& synth, RegistrationSet set, std::uint64_t identity_seed,
                          const RegistrationProtocol& protocol = {});

  // Decode figures of the frames made so far.
  std::uint64_t frames() const { return frames_; }
  std::uint64_t points() const { return points_; }

 private:
  DecodedPairMaker(const SensorConfig& config, StructuredLightSimulator sim, SpeckleDecoder decoder);
  Status decode_posed(const RenderMesh& standard_mesh, const HeadPose& pose, std::uint64_t identity_seed,
                      std::uint32_t frame, SparseFrame& out);

  SensorConfig config_;
  StructuredLightSimulator sim_;
  SpeckleDecoder decoder_;
  std::unique_ptr<IrFrame> ir_ = std::make_unique<IrFrame>();
  std::uint64_t frames_ = 0, points_ = 0;
};

}  // namespace sparseface
