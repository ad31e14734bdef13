// Coordinate maps and depth maps: a sparse frame rendered onto a pixel grid
// (the orthographic projection of map_geometry.h) and filled between its
// samples (map_fill.h). DRNet reads coordinate maps (x, y, z per pixel),
// FRNet reads depth maps.
//
// Rendering rules: points outside the map and points with a non-finite
// coordinate are dropped; when several points land in one pixel the one
// nearest to the sensor (smallest z) wins, the first of them on a tie, because
// a nearer point hides a farther one on the same line of sight. Values are
// relative to MapGeometry::center, in mm; pixels that are not valid hold 0.
//
// The functions that take an output map and a FillScratch reuse their
// buffers: after the first frame of a given size they allocate nothing.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "geometry/map_fill.h"
#include "geometry/map_geometry.h"

namespace sparseface {

struct CoordinateMap {
  int width = 0;
  int height = 0;
  // Planar, row-major: pixel (row, col) is element row * width + col.
  std::vector<float> x, y, z;          // point - center, mm
  std::vector<std::uint8_t> mask;      // 1 = valid (measured or filled)
  std::vector<std::uint8_t> measured;  // 1 = a point landed here

  std::size_t index(int row, int col) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + static_cast<std::size_t>(col);
  }
};

struct DepthMap {
  int width = 0;
  int height = 0;
  std::vector<float> depth;            // z - center.z, mm; planar, row-major
  std::vector<std::uint8_t> mask;      // 1 = valid (measured or filled)
  std::vector<std::uint8_t> measured;  // 1 = a point landed here

  std::size_t index(int row, int col) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + static_cast<std::size_t>(col);
  }
};

CoordinateMap make_coordinate_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry,
                                  const FillOptions& options = {});
void make_coordinate_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry,
                         const FillOptions& options, CoordinateMap& out, FillScratch& scratch);

// The same projection, rules and fill as the coordinate map; depth equals the
// coordinate map's z channel exactly.
DepthMap make_depth_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry,
                        const FillOptions& options = {});
void make_depth_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry, const FillOptions& options,
                    DepthMap& out, FillScratch& scratch);

}  // namespace sparseface
