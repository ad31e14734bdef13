#include "geometry/point_cloud.h"

namespace sparseface {

Eigen::Vector3d PointCloud::centroid() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Point3f& p : points) sum += p.cast<double>();
  return points.empty() ? sum : Eigen::Vector3d(sum / static_cast<double>(points.size()));
}

void PointCloud::transform(const RigidTransform& t) {
  const Eigen::Matrix3f r = t.rotation.matrix().cast<float>();
  const Eigen::Vector3f v = t.translation.cast<float>();
  for (Point3f& p : points) p = r * p + v;
}

Bounds3 bounds(const std::vector<Point3f>& points) {
  Bounds3 b;
  for (const Point3f& p : points) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

}  // namespace sparseface
