#include "geometry/normals.h"

#include <Eigen/Eigenvalues>
#include <array>
#include <string>

namespace sparseface {
namespace {

// Towards the camera at the origin: flip n when it points away from it.
Eigen::Vector3f face_sensor(Eigen::Vector3f n, const Eigen::Vector3f& p) {
  return n.dot(p) > 0.0f ? Eigen::Vector3f(-n) : n;
}

}  // namespace

Status estimate_normals(const KdTree& tree, std::span<Eigen::Vector3f> normals, std::size_t k) {
  if (normals.size() != tree.size()) {
    return Error{ErrorCode::kInvalidArgument, "estimate_normals: " + std::to_string(normals.size()) + " normals for " +
                                                  std::to_string(tree.size()) + " points"};
  }
  if (k < 3 || k > kMaxNormalNeighbors) {
    return Error{ErrorCode::kInvalidArgument, "estimate_normals: k = " + std::to_string(k) + " is outside [3, " +
                                                  std::to_string(kMaxNormalNeighbors) + "]"};
  }
  if (tree.size() < 3) {
    return Error{ErrorCode::kInvalidArgument,
                 "estimate_normals: " + std::to_string(tree.size()) + " points cannot define a plane"};
  }
  std::array<std::uint32_t, kMaxNormalNeighbors> index{};
  std::array<float, kMaxNormalNeighbors> distance_sq{};
  const std::span<const Eigen::Vector3f> points = tree.points();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::size_t found = tree.knn(points[i], std::span(index.data(), k), std::span(distance_sq.data(), k));
    // Double precision and the neighbourhood's own mean: at 300 mm from the
    // sensor a float covariance of raw coordinates loses the plane's thin axis.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t j = 0; j < found; ++j) mean += points[index[j]].cast<double>();
    mean /= static_cast<double>(found);
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (std::size_t j = 0; j < found; ++j) {
      const Eigen::Vector3d d = points[index[j]].cast<double>() - mean;
      covariance.noalias() += d * d.transpose();
    }
    if (covariance.trace() <= 0.0) {
      normals[i] = -points[i].normalized();
      continue;
    }
    // The closed-form 3x3 solver: cheaper than the iterative one, and exact
    // enough in double for a mean-centred covariance.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(covariance);
    // Eigenvalues come sorted ascending: column 0 is the plane's normal.
    normals[i] = face_sensor(solver.eigenvectors().col(0).cast<float>(), points[i]);
  }
  return ok_status();
}

}  // namespace sparseface
