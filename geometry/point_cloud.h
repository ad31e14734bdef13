// Variable-size point clouds for work inside one process (dense scans,
// fused clouds). Frames that cross a process boundary use SparseFrame.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "geometry/rigid_transform.h"

namespace sparseface {

using Point3f = Eigen::Vector3f;

struct PointCloud {
  std::vector<Point3f> points;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  Eigen::Vector3d centroid() const;
  void transform(const RigidTransform& t);
};

// Axis-aligned bounds of a cloud; empty clouds give min > max.
struct Bounds3 {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f max = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
};
Bounds3 bounds(const std::vector<Point3f>& points);

}  // namespace sparseface
