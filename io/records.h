// What the synthesiser produces and the dataset files store: sparse
// sequences and registration pairs with their ground truth.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "geometry/quaternion.h"
#include "geometry/rigid_transform.h"
#include "frames/sparse_frame.h"

namespace sparseface {

// The protocol's head pose: x -> R (x - p) + p + t for every point x at the
// standard pose, pivot p = (0, 0, 300) (the placement nose tip).
struct HeadPose {
  EulerDegrees euler;                                     // degrees
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // mm

  Quaternion rotation() const { return Quaternion::from_euler(euler); }
  // As a rigid transform of camera coordinates.
  RigidTransform transform() const;
};

inline const Eigen::Vector3d kPosePivot{0.0, 0.0, 300.0};

inline RigidTransform HeadPose::transform() const {
  return RigidTransform::about_pivot(rotation(), kPosePivot, translation);
}

// One burst: frame 0 is the reference, frames 1.. are posed.
struct SequenceRecord {
  std::uint64_t identity_seed = 0;
  std::uint32_t scan = 0;           // j: 0 = gallery / registration scan
  std::vector<HeadPose> poses;      // one per frame
  std::vector<SparseFrame> frames;  // one per frame, sealed
};

// A registration pair. Ground truth, as PROTOCOLS.md defines it:
// x_target - c = R (x_source - c) + t with c the target frame's centroid.
struct PairRecord {
  std::uint64_t identity_seed = 0;
  std::uint32_t scan = 0;
  std::uint32_t source_index = 1;  // frame numbers within the scan
  std::uint32_t target_index = 0;
  HeadPose source_pose;
  HeadPose target_pose;
  SparseFrame source;
  SparseFrame target;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // c, mm
  RigidTransform truth;                                // (R, t) about c
};

}  // namespace sparseface
