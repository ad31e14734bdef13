// RayCaster: nearest ray-triangle hits from one fixed origin (the camera or
// the projector centre), for the structured-light simulator's thousands of
// dot rays per frame.
//
// Every ray leaves the same point, so a triangle entirely in front of the
// origin (z greater than the origin's) is hit by exactly the rays whose
// normalised direction (x / z, y / z) lies in the triangle's projection; the
// caster buckets each triangle by the bounds of that projection in an
// angular grid (cells of about one pixel at f = 554, so a cell holds a few
// triangles) and tests only the candidates of the ray's cell with
// Moller-Trumbore. Triangles that reach the origin's z plane (no bounded
// projection) or whose projection spans a very large part of the grid are
// tested for every ray instead; rays pointing backwards (z <= 0) test all
// triangles. The result is the same as testing every triangle.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "synth/render.h"

namespace sparseface {

struct RayHit {
  double distance = 0.0;  // along the unit direction, mm
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  std::uint32_t triangle = 0;  // index into the mesh's triangles
};

class RayCaster {
 public:
  // Angular cell size (normalised image units): one pixel at f = 554.26.
  static constexpr double kDefaultCellSize = 1.0 / 554.26;

  RayCaster(const RenderMesh& mesh, const Eigen::Vector3d& origin, double cell_size = kDefaultCellSize);

  // Nearest hit (front or back face) of the ray origin + t * direction / |direction|,
  // t > 0; ties in distance go to the lower triangle index. nullopt for no
  // hit or a zero/non-finite direction.
  std::optional<RayHit> cast(const Eigen::Vector3d& direction) const;

  const Eigen::Vector3d& origin() const { return origin_; }
  std::size_t triangle_count() const { return triangles_.size(); }

 private:
  // A triangle relative to the origin: first vertex and two edges.
  struct Triangle {
    Eigen::Vector3d v0, e1, e2;
  };
  // Moller-Trumbore; updates best_t / best_index when this triangle is nearer.
  void test(std::uint32_t index, const Eigen::Vector3d& dir, double& best_t, std::uint32_t& best_index) const;

  Eigen::Vector3d origin_;
  std::vector<Triangle> triangles_;
  // Grid over [x0, x0 + nx * cell) x [y0, y0 + ny * cell) in (x / z, y / z).
  double cell_ = kDefaultCellSize;
  double x0_ = 0.0, y0_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> cell_start_;  // CSR: nx * ny + 1 offsets into cell_items_
  std::vector<std::uint32_t> cell_items_;
  std::vector<std::uint32_t> always_;  // tested for every ray
};

}  // namespace sparseface
