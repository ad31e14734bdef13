#include "synth/poses.h"

namespace sparseface {

HeadPose draw_pose(ProtocolRng& rng, const PoseRanges& r) {
  HeadPose pose;
  pose.euler.roll = rng.uniform(-r.roll_deg, r.roll_deg);
  pose.euler.pitch = rng.uniform(-r.pitch_deg, r.pitch_deg);
  pose.euler.yaw = rng.uniform(-r.yaw_deg, r.yaw_deg);
  for (int a = 0; a < 3; ++a) pose.translation[a] = rng.uniform(-r.translation_mm, r.translation_mm);
  return pose;
}

HeadPose draw_difficult_pose(ProtocolRng& rng, const DifficultPoseRanges& r) {
  HeadPose pose;
  pose.euler.roll = rng.uniform(r.roll_min_deg, r.roll_max_deg);
  if (rng.uniform() < 0.5) pose.euler.roll = -pose.euler.roll;
  pose.euler.pitch = rng.uniform(-r.pitch_deg, r.pitch_deg);
  pose.euler.yaw = rng.uniform(r.yaw_min_deg, r.yaw_max_deg);
  if (rng.uniform() < 0.5) pose.euler.yaw = -pose.euler.yaw;
  for (int a = 0; a < 3; ++a) pose.translation[a] = rng.uniform(-r.translation_mm, r.translation_mm);
  return pose;
}

HeadPose compose(const HeadPose& a, const HeadPose& b) {
  const RigidTransform t = a.transform() * b.transform();
  HeadPose out;
  out.euler = t.rotation.euler();
  out.translation = t.translation_about(kPosePivot);
  return out;
}

RigidTransform pair_truth(const HeadPose& source, const HeadPose& target, const Eigen::Vector3d& c) {
  // x_s = R1 (x0 - p) + p + t1, x_t = R2 (x0 - p) + p + t2  =>
  // x_t = R (x_s - p - t1) + p + t2 with R = R2 R1^T; about c:
  // t = R (c - p - t1) + p + t2 - c.
  const Eigen::Matrix3d r1 = source.rotation().matrix(), r2 = target.rotation().matrix();
  const Eigen::Matrix3d r = r2 * r1.transpose();
  RigidTransform truth;
  truth.rotation = Quaternion::from_matrix(r);
  truth.translation = r * (c - kPosePivot - source.translation) + kPosePivot + target.translation - c;
  return truth;
}

}  // namespace sparseface
