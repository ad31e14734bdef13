#include "eval/previews.h"

#include "geometry/frame_points.h"
#include "io/colorize.h"
#include "io/ply.h"
#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sparseface::eval {

namespace {

// The map's extent about its centre, in mm, ticks every 50 mm (or finer for small maps).
Axis map_axis(const char* label, int pixels, float pixel_mm) {
  const double half = 0.5 * pixels * static_cast<double>(pixel_mm);
  const double tick = half >= 50.0 ? 50.0 : half >= 10.0 ? 10.0 : 1.0;
  return {label, -half, half, tick};
}

ImageFigure map_figure(const std::string& title, int width, int height, std::vector<std::uint8_t> rgb, float pixel_mm) {
  ImageFigure f;
  f.title = title;
  f.image = {width, height, std::move(rgb)};
  f.x = map_axis("x relative to the centre (mm)", width, pixel_mm);
  f.y = map_axis("y relative to the centre (mm, down)", height, pixel_mm);
  return f;
}

}  // namespace

Status write_coordinate_map_png(const std::filesystem::path& path, const CoordinateMap& map, const std::string& title,
                                float pixel_mm) {
  ImageFigure f = map_figure(title, map.width, map.height,
                             colorize_coordinates(map.x, map.y, map.z, map.mask, map.width, map.height), pixel_mm);
  f.legend = {{"x: red, over its range", {255, 0, 0}},
              {"y: green", {0, 255, 0}},
              {"z: blue", {0, 0, 255}},
              {"no data", {0, 0, 0}}};
  return write_png(path, f);
}

Status write_depth_map_png(const std::filesystem::path& path, const DepthMap& map, const std::string& title,
                           float pixel_mm) {
  double near = std::numeric_limits<double>::infinity(), far = -near;
  for (std::size_t i = 0; i < map.depth.size(); ++i) {
    if (map.mask[i] == 0 || !std::isfinite(map.depth[i])) continue;
    near = std::min(near, double{map.depth[i]});
    far = std::max(far, double{map.depth[i]});
  }
  ImageFigure f =
      map_figure(title, map.width, map.height, colorize_depth(map.depth, map.mask, map.width, map.height), pixel_mm);
  f.legend = {{"no data", {0, 0, 0}}};
  if (near <= far) f.colour_bar = ColourBar{"depth relative to the centre (mm; near = yellow)", near, far};
  return write_png(path, f);
}

Status write_pair_previews(const std::filesystem::path& dir, const PairRecord& pair, const MapGeometry& maps) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{ErrorCode::kIo, dir.string() + ": " + ec.message()};
  const std::string stem = (dir / ("pair_" + std::to_string(pair.identity_seed))).string();
  if (Status s = write_ply(stem + "_source.ply", pair.source); !s) return s;
  if (Status s = write_ply(stem + "_target.ply", pair.target); !s) return s;

  // The source moved by the ground truth: should lie on the target.
  std::vector<Eigen::Vector3f> moved = frame_points(pair.source);
  const Eigen::Matrix3d r = pair.truth.rotation.matrix();
  for (Eigen::Vector3f& p : moved) {
    p = (r * (p.cast<double>() - pair.centroid) + pair.truth.translation + pair.centroid).cast<float>();
  }
  if (Status s = write_ply(stem + "_source_on_target.ply", moved); !s) return s;

  MapGeometry geometry = maps;
  geometry.center = pair.centroid.cast<float>();
  for (const auto& [frame, name] : {std::pair{&pair.source, "source"}, std::pair{&pair.target, "target"}}) {
    const CoordinateMap map = make_coordinate_map(frame_points(*frame), geometry);
    const std::string title = std::string("Coordinate map of the ") + name + " frame, identity " +
                              std::to_string(pair.identity_seed) + " (about the target centroid)";
    if (Status s = write_coordinate_map_png(stem + "_" + name + "_coordinates.png", map, title, geometry.pixel_mm); !s)
      return s;
  }
  return ok_status();
}

}  // namespace sparseface::eval
