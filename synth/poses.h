// Head-pose draws of the protocol (P = 2).
#pragma once

#include "common/random.h"
#include "io/records.h"

namespace sparseface {

// Symmetric ranges: roll U[-roll, roll] and so on; translation per axis.
struct PoseRanges {
  double roll_deg = 45.0;
  double pitch_deg = 20.0;
  double yaw_deg = 30.0;
  double translation_mm = 8.0;
};

// The difficult set: |roll| in [roll_min, roll_max] and |yaw| in
// [yaw_min, yaw_max] with independent signs; pitch and translation symmetric.
struct DifficultPoseRanges {
  double roll_min_deg = 30.0, roll_max_deg = 45.0;
  double yaw_min_deg = 20.0, yaw_max_deg = 30.0;
  double pitch_deg = 20.0;
  double translation_mm = 8.0;
};

// roll, pitch, yaw, tx, ty, tz: six uniforms.
HeadPose draw_pose(ProtocolRng& rng, const PoseRanges& ranges);
// |roll|, its sign, pitch, |yaw|, its sign, tx, ty, tz: eight uniforms.
HeadPose draw_difficult_pose(ProtocolRng& rng, const DifficultPoseRanges& ranges);

// a after b, both about the pivot: x -> a(b(x)).
HeadPose compose(const HeadPose& a, const HeadPose& b);

// Ground truth of a pair: x_target - c = R (x_source - c) + t.
RigidTransform pair_truth(const HeadPose& source, const HeadPose& target, const Eigen::Vector3d& target_centroid);

}  // namespace sparseface
