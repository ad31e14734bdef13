#include "eval/previews.h"

#include "geometry/frame_points.h"
#include "io/colorize.h"
#include "io/ply.h"
#include "io/png.h"

namespace sparseface::eval {

Status write_coordinate_map_png(const std::filesystem::path& path, const CoordinateMap& map) {
  const auto rgb = colorize_coordinates(map.x, map.y, map.z, map.mask, map.width, map.height);
  return write_png_rgb8(path, map.width, map.height, rgb);
}

Status write_depth_map_png(const std::filesystem::path& path, const DepthMap& map) {
  const auto rgb = colorize_depth(map.depth, map.mask, map.width, map.height);
  return write_png_rgb8(path, map.width, map.height, rgb);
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
    if (Status s = write_coordinate_map_png(stem + "_" + name + "_coordinates.png", map); !s) return s;
  }
  return ok_status();
}

}  // namespace sparseface::eval
