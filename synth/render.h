// The dense scan: a z-buffer render of a triangle mesh by the protocol's
// pinhole camera, one point per covered pixel centre.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/point_cloud.h"

namespace sparseface {

// Pixel (i, j), integers measured from the principal point on the axis, is
// the ray through (i / f, j / f, 1).
struct PinholeCamera {
  double focal_px = 500.0;
};

// What a triangle belongs to; becomes a point flag in the scan.
enum class Surface : std::uint8_t { kFace = 0, kOccluder = 1 };

struct RenderMesh {
  std::vector<Eigen::Vector3f> vertices;                // camera frame, mm
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise seen from outside
  std::vector<Surface> surface;                         // one per triangle
};

// Points in pixel order (rows from the top, each row left to right).
struct DenseScan {
  std::vector<Point3f> points;
  std::vector<std::int32_t> pixel_i;  // column from the principal point
  std::vector<std::int32_t> pixel_j;  // row from the principal point
  std::vector<Surface> surface;
  std::vector<std::uint32_t> triangle;  // the mesh triangle each point lies on

  std::size_t size() const { return points.size(); }
};

// Back faces culled (a face seen from behind is hidden by its own front);
// depth is the exact ray-plane intersection of the nearest triangle.
DenseScan render_dense_scan(const RenderMesh& mesh, const PinholeCamera& camera);

}  // namespace sparseface
