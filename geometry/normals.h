// Surface normals of a sparse cloud from its k nearest neighbours, for
// point-to-plane ICP.
//
// k nearest (the point itself included), not a radius: sparse frames have
// neighbours about 3 mm apart, and a fixed radius leaves many points with too
// few neighbours for a plane (Open3D then silently answers (0, 0, 1)). The
// normal is the eigenvector of the neighbourhood's covariance with the
// smallest eigenvalue, oriented towards the sensor (the camera at the origin
// looking along +z), so n . p <= 0 for every point p.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>

#include "common/result.h"
#include "geometry/kdtree.h"

namespace sparseface {

inline constexpr std::size_t kNormalNeighbors = 30;     // PROTOCOLS.md's ICP baseline
inline constexpr std::size_t kMaxNormalNeighbors = 64;  // the stack buffer's size

// Writes one unit normal per point of `tree` into `normals` (same size as the
// tree). Allocates nothing. kInvalidArgument when the sizes differ, k is
// outside [3, kMaxNormalNeighbors] or the tree holds fewer than 3 points.
// A neighbourhood with no plane at all (every neighbour the same point) gets
// the normal that faces the sensor along the viewing ray.
Status estimate_normals(const KdTree& tree, std::span<Eigen::Vector3f> normals, std::size_t k = kNormalNeighbors);

}  // namespace sparseface
