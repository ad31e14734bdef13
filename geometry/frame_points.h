// A SparseFrame's points as Eigen vectors, for the geometry functions that
// take spans of points.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "frames/sparse_frame.h"

namespace sparseface {

inline void frame_points(const SparseFrame& frame, std::vector<Eigen::Vector3f>& out) {
  const std::uint32_t n = frame.count <= kSparseFrameCapacity ? frame.count : 0;
  out.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) out[i] = {frame.xyz[i][0], frame.xyz[i][1], frame.xyz[i][2]};
}

inline std::vector<Eigen::Vector3f> frame_points(const SparseFrame& frame) {
  std::vector<Eigen::Vector3f> out;
  frame_points(frame, out);
  return out;
}

}  // namespace sparseface
