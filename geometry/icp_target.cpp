#include "geometry/icp_target.h"

#include <cmath>
#include <string>

namespace sparseface {

IcpTarget::IcpTarget() {
  points_.reserve(kSparseFrameCapacity);
  normals_.reserve(kSparseFrameCapacity);
}

Status IcpTarget::prepare(const SparseFrame& frame, bool with_normals, std::size_t normal_neighbors) {
  prepared_ = false;
  if (const FrameCheck c = check(frame); c != FrameCheck::kOk) {
    return Error{ErrorCode::kInvalidArgument, std::string("ICP target frame rejected: ") + to_string(c)};
  }
  points_.resize(frame.count);
  for (std::uint32_t i = 0; i < frame.count; ++i) points_[i] = {frame.xyz[i][0], frame.xyz[i][1], frame.xyz[i][2]};
  return prepare(std::span<const Eigen::Vector3f>(points_), with_normals, normal_neighbors);
}

Status IcpTarget::prepare(std::span<const Eigen::Vector3f> points, bool with_normals, std::size_t normal_neighbors) {
  prepared_ = false;
  if (points.size() < 3 || points.size() > kSparseFrameCapacity) {
    return Error{ErrorCode::kInvalidArgument, "ICP target has " + std::to_string(points.size()) + " points (3 to " +
                                                  std::to_string(kSparseFrameCapacity) + ")"};
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) return Error{ErrorCode::kInvalidArgument, "ICP target has a non-finite point"};
    sum += p.cast<double>();
  }
  // points may already be points_ (the frame overload fills it first).
  if (points.data() != points_.data()) points_.assign(points.begin(), points.end());
  centroid_ = sum / static_cast<double>(points_.size());
  tree_.build(points_);
  grid_.build(points_);
  normals_.clear();
  if (with_normals) {
    normals_.resize(points_.size());
    if (Status s = estimate_normals(tree_, normals_, normal_neighbors); !s) {
      normals_.clear();
      return s;
    }
  }
  prepared_ = true;
  return ok_status();
}

}  // namespace sparseface
