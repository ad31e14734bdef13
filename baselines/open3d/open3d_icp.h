// Open3D's ICP (open3d::pipelines::registration::RegistrationICP, Open3D
// 0.16 from Debian) run exactly as PROTOCOLS.md's ICP baseline: initial guess
// the centroid translation, target normals from the 30 nearest neighbours
// oriented towards the sensor, maximum correspondence distance 20 mm, at most
// 50 iterations, relative fitness and RMSE 1e-6, one thread. It is the
// outside reference that shows the project's own ICP (geometry/icp.h) is no
// straw man.
#pragma once

#include <Eigen/Core>
#include <span>

#include "common/result.h"
#include "geometry/icp.h"
#include "geometry/rigid_transform.h"

namespace sparseface {

enum class Open3dIcpMethod { kPointToPoint, kPointToPlane };

struct Open3dIcpResult {
  RigidTransform transform;  // source -> target, camera coordinates
  double fitness = 0.0;
  double inlier_rmse_mm = 0.0;
};

// Everything from the two clouds to the transform (Open3D's point clouds,
// its KD-tree and normals included), so that its time compares with ours.
// kInvalidArgument for clouds with fewer than 3 points or non-finite points.
Result<Open3dIcpResult> open3d_icp(std::span<const Eigen::Vector3f> source, std::span<const Eigen::Vector3f> target,
                                   Open3dIcpMethod method, const IcpCriteria& criteria = {});

}  // namespace sparseface
