#include "capture/dot_pattern.h"

#include <cmath>
#include <unordered_map>

#include "common/random.h"

namespace sparseface {

DotPattern make_dot_pattern(const SensorConfig& config) {
  const CameraIntrinsics& cam = config.camera;
  const ProjectorConfig& proj = config.projector;
  // A camera pixel u sees projector direction x_p = (u - cx) / f - B / Z; over
  // [min_depth, max_depth] that spans an extra B / min_depth on the left.
  const double f = proj.focal_px;
  const double x0 = (-cam.cx - 0.5) / cam.focal_px - proj.baseline_mm / config.min_depth_mm;
  const double x1 = (cam.width - 0.5 - cam.cx) / cam.focal_px;
  const double y0 = (-cam.cy - 0.5) / cam.focal_px, y1 = (cam.height - 0.5 - cam.cy) / cam.focal_px;
  // Density: dot_count over the camera's own field of view.
  const double camera_area = (cam.width / cam.focal_px) * (cam.height / cam.focal_px);
  const auto total = static_cast<std::uint64_t>(std::llround(proj.dot_count * (x1 - x0) * (y1 - y0) / camera_area));
  const double min_spacing = proj.min_dot_spacing_px / f;

  ProtocolRng rng(proj.pattern_seed);
  DotPattern pattern;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  // Grid cells of one minimum spacing: a dot's neighbours are in the 3 x 3 cells around it.
  const auto key = [](std::int64_t gx, std::int64_t gy) {
    return (gy << 32) ^ static_cast<std::int64_t>(static_cast<std::uint32_t>(gx));
  };
  for (std::uint64_t attempt = 0; pattern.directions.size() < total && attempt < 50 * total; ++attempt) {
    const Eigen::Vector2d d(rng.uniform(x0, x1), rng.uniform(y0, y1));
    bool free = true;
    const auto gx = static_cast<std::int64_t>(std::floor(d.x() / min_spacing));
    const auto gy = static_cast<std::int64_t>(std::floor(d.y() / min_spacing));
    for (std::int64_t dy = -1; dy <= 1 && free; ++dy) {
      for (std::int64_t dx = -1; dx <= 1 && free; ++dx) {
        auto it = grid.find(key(gx + dx, gy + dy));
        if (it == grid.end()) continue;
        for (std::uint32_t other : it->second) {
          if ((pattern.directions[other] - d).norm() < min_spacing) {
            free = false;
            break;
          }
        }
      }
    }
    if (!free) continue;
    grid[key(gx, gy)].push_back(static_cast<std::uint32_t>(pattern.directions.size()));
    pattern.directions.push_back(d);
  }
  return pattern;
}

}  // namespace sparseface
