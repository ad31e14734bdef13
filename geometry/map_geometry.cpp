#include "geometry/map_geometry.h"

namespace sparseface {

std::optional<Pixel> project_to_pixel(const Eigen::Vector3f& point, const MapGeometry& g) {
  const float u = (point.x() - g.center.x()) / g.pixel_mm + 0.5f * static_cast<float>(g.width);
  const float v = (point.y() - g.center.y()) / g.pixel_mm + 0.5f * static_cast<float>(g.height);
  // Range test before the conversion to int: converting a float outside int's
  // range is undefined, and the comparisons are false for NaN, so NaN drops too.
  if (!(u >= 0.0f && u < static_cast<float>(g.width) && v >= 0.0f && v < static_cast<float>(g.height))) {
    return std::nullopt;
  }
  // u, v >= 0, so truncation is floor.
  return Pixel{static_cast<int>(v), static_cast<int>(u)};
}

Eigen::Vector2f pixel_center(const Pixel& pixel, const MapGeometry& g) {
  return {g.center.x() + (static_cast<float>(pixel.col) + 0.5f - 0.5f * static_cast<float>(g.width)) * g.pixel_mm,
          g.center.y() + (static_cast<float>(pixel.row) + 0.5f - 0.5f * static_cast<float>(g.height)) * g.pixel_mm};
}

}  // namespace sparseface
