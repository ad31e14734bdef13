// Where a 3-D point lands in a coordinate or depth map: an orthographic
// projection along the camera's z axis onto a square pixel grid centred on a
// chosen point (for example the face's centroid or nose tip).
//
// Why orthographic and not the sensor's perspective: the map's pixel size in
// mm is then the same wherever the face is, so a face 250 mm and one 400 mm
// from the sensor fill the same number of pixels and the networks see one
// scale. Nothing is lost by ignoring the perspective: every valid pixel carries
// its point's coordinates (relative to the centre) as values, so the geometry
// lives in the values, not in the pixel positions.
#pragma once

#include <Eigen/Core>
#include <optional>

namespace sparseface {

struct MapGeometry {
  int width = 256;
  int height = 256;
  float pixel_mm = 0.78125f;  // 200 mm across at 256 px
  // The point that projects to the middle of the map (between the pixels
  // width/2 - 1 and width/2 for an even width); map values are relative to it.
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
};

struct Pixel {
  int row = 0;  // 0 at the top; rows go down with +y (camera y points down)
  int col = 0;  // 0 at the left; columns go right with +x
};

// column = floor((x - center.x) / pixel_mm + width / 2),
// row    = floor((y - center.y) / pixel_mm + height / 2);
// nothing for a point that falls outside the map or has a non-finite x or y.
std::optional<Pixel> project_to_pixel(const Eigen::Vector3f& point, const MapGeometry& geometry);

// The camera-frame (x, y) of a pixel's centre: the inverse of
// project_to_pixel for the middle of the pixel.
Eigen::Vector2f pixel_center(const Pixel& pixel, const MapGeometry& geometry);

}  // namespace sparseface
