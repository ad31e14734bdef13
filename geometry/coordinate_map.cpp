#include "geometry/coordinate_map.h"

#include <algorithm>
#include <array>

namespace sparseface {
namespace {

std::size_t pixel_count(const MapGeometry& g) {
  return static_cast<std::size_t>(std::max(g.width, 0)) * static_cast<std::size_t>(std::max(g.height, 0));
}

// Writes each point that lands in the map into its pixel (nearest wins).
// x and y are empty for a depth map, which keeps only z.
void rasterize(std::span<const Eigen::Vector3f> points, const MapGeometry& g, std::span<float> x, std::span<float> y,
               std::span<float> z, std::span<std::uint8_t> measured) {
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const std::optional<Pixel> pixel = project_to_pixel(p, g);
    if (!pixel) continue;
    const std::size_t i =
        static_cast<std::size_t>(pixel->row) * static_cast<std::size_t>(g.width) + static_cast<std::size_t>(pixel->col);
    const float dz = p.z() - g.center.z();
    if (measured[i] != 0 && !(dz < z[i])) continue;  // an earlier point is nearer (or as near)
    measured[i] = 1;
    z[i] = dz;
    if (!x.empty()) {
      x[i] = p.x() - g.center.x();
      y[i] = p.y() - g.center.y();
    }
  }
}

}  // namespace

void make_coordinate_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry,
                         const FillOptions& options, CoordinateMap& out, FillScratch& scratch) {
  const std::size_t n = pixel_count(geometry);
  out.width = std::max(geometry.width, 0);
  out.height = std::max(geometry.height, 0);
  // assign() keeps the capacity, so a reused map does not reallocate.
  out.x.assign(n, 0.0f);
  out.y.assign(n, 0.0f);
  out.z.assign(n, 0.0f);
  out.mask.assign(n, 0);
  out.measured.assign(n, 0);
  rasterize(points, geometry, out.x, out.y, out.z, out.measured);
  const std::array<std::span<float>, 3> channels{out.x, out.y, out.z};
  fill_unmeasured(out.width, out.height, geometry.pixel_mm, options, out.measured, channels, out.mask, scratch);
}

CoordinateMap make_coordinate_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry,
                                  const FillOptions& options) {
  CoordinateMap map;
  FillScratch scratch;
  make_coordinate_map(points, geometry, options, map, scratch);
  return map;
}

void make_depth_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry, const FillOptions& options,
                    DepthMap& out, FillScratch& scratch) {
  const std::size_t n = pixel_count(geometry);
  out.width = std::max(geometry.width, 0);
  out.height = std::max(geometry.height, 0);
  out.depth.assign(n, 0.0f);
  out.mask.assign(n, 0);
  out.measured.assign(n, 0);
  rasterize(points, geometry, {}, {}, out.depth, out.measured);
  const std::array<std::span<float>, 1> channels{out.depth};
  fill_unmeasured(out.width, out.height, geometry.pixel_mm, options, out.measured, channels, out.mask, scratch);
}

DepthMap make_depth_map(std::span<const Eigen::Vector3f> points, const MapGeometry& geometry,
                        const FillOptions& options) {
  DepthMap map;
  FillScratch scratch;
  make_depth_map(points, geometry, options, map, scratch);
  return map;
}

}  // namespace sparseface
