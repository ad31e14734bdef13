// The scenes of PROTOCOLS.md's sensor protocol: test identity s (or any
// other seed) with its registration-set expression (P = 1) and a head pose in
// the unlock protocol's genuine range (P = 2: roll U[-5, 5], pitch U[-15, 15],
// yaw U[-20, 20] degrees), its nose-tip pivot moved to (0, 0, distance).
// `sparseface eval sensor` and bench/capture_bench both render these, so
// their figures are of one scene set (the decoded registration pairs take
// the registration sets' poses instead: capture/sim/decoded_pairs.h).
#pragma once

#include <cstdint>

#include "synth/poses.h"
#include "synth/synthesizer.h"

namespace sparseface {

RenderMesh sensor_scene(const FaceSynthesizer& synth, std::uint64_t seed, double distance_mm);

// A mesh at the standard pose moved to head pose `pose` (about the pivot,
// PROTOCOLS.md), for rendering with the structured-light simulator.
RenderMesh posed_mesh(RenderMesh mesh, const HeadPose& pose);

}  // namespace sparseface
