#include "baselines/open3d/open3d_icp.h"

#include <omp.h>

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

#include "geometry/normals.h"

namespace sparseface {
namespace {

namespace reg = open3d::pipelines::registration;

Result<open3d::geometry::PointCloud> to_open3d(std::span<const Eigen::Vector3f> points, const char* which) {
  if (points.size() < 3)
    return Error{ErrorCode::kInvalidArgument, std::string("Open3D ICP: the ") + which + " has fewer than 3 points"};
  open3d::geometry::PointCloud cloud;
  cloud.points_.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite())
      return Error{ErrorCode::kInvalidArgument, std::string("Open3D ICP: the ") + which + " has a non-finite point"};
    cloud.points_.push_back(p.cast<double>());
  }
  return cloud;
}

}  // namespace

Result<Open3dIcpResult> open3d_icp(std::span<const Eigen::Vector3f> source, std::span<const Eigen::Vector3f> target,
                                   Open3dIcpMethod method, const IcpCriteria& criteria) {
  // The protocol times one core; Open3D's normals and correspondence search
  // would otherwise use every core through OpenMP.
  omp_set_num_threads(1);
  auto src = to_open3d(source, "source");
  if (!src) return src.error();
  auto tgt = to_open3d(target, "target");
  if (!tgt) return tgt.error();
  if (method == Open3dIcpMethod::kPointToPlane) {
    tgt->EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(static_cast<int>(kNormalNeighbors)));
    tgt->OrientNormalsTowardsCameraLocation(Eigen::Vector3d::Zero());
  }
  Eigen::Matrix4d init = Eigen::Matrix4d::Identity();
  init.topRightCorner<3, 1>() = tgt->GetCenter() - src->GetCenter();
  const reg::ICPConvergenceCriteria stop(criteria.relative_fitness, criteria.relative_rmse,
                                         static_cast<int>(criteria.max_iterations));
  const double reach = criteria.max_correspondence_distance_mm;
  const reg::RegistrationResult r =
      method == Open3dIcpMethod::kPointToPlane
          ? reg::RegistrationICP(*src, *tgt, reach, init, reg::TransformationEstimationPointToPlane(), stop)
          : reg::RegistrationICP(*src, *tgt, reach, init, reg::TransformationEstimationPointToPoint(false), stop);
  Open3dIcpResult out;
  out.transform = RigidTransform::from_matrix(r.transformation_);
  out.fitness = r.fitness_;
  out.inlier_rmse_mm = r.inlier_rmse_;
  return out;
}

}  // namespace sparseface
