#include "capture/sim/ray_caster.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace sparseface {
namespace {

// A vertex this close to the origin's z plane (or behind it) gives the
// triangle no bounded projection: it is tested for every ray.
constexpr double kMinDepth = 1e-6;  // mm
// Projected bounds are widened by this much (normalised units, ~1e-7 mm at
// 100 mm) so that a ray through a triangle's edge or corner still finds it
// despite rounding in x / z.
constexpr double kBoundsPad = 1e-9;
// Grid limits: beyond them cells grow; a triangle covering more base cells
// than kMaxCellsPerTriangle (a wall, a calibration plane) is tested for every ray.
constexpr std::int64_t kMaxGridSide = 4096;
constexpr std::int64_t kMaxCellsPerTriangle = 4096;
// At most this many cells per triangle overall (but kMinCellBudget at
// least): a face of 17,000 triangles at 300 mm needs ~10 at one pixel a cell.
constexpr double kCellsPerTriangle = 32.0;
constexpr std::int64_t kMinCellBudget = 1 << 16;
// Hits nearer than this to the origin are the origin's own surface.
constexpr double kMinDistance = 1e-9;  // mm

}  // namespace

RayCaster::RayCaster(const RenderMesh& mesh, const Eigen::Vector3d& origin, double cell_size)
    : origin_(origin), cell_(cell_size > 0.0 && std::isfinite(cell_size) ? cell_size : kDefaultCellSize) {
  const std::size_t count = mesh.triangles.size();
  triangles_.resize(count);
  // Per triangle: its projected bounds (for those in the grid).
  struct Bounds {
    double x_min, x_max, y_min, y_max;
  };
  std::vector<Bounds> bounds(count);
  std::vector<std::uint8_t> kind(count, 0);  // 0: grid, 1: always, 2: never (invalid or degenerate)
  double gx_min = std::numeric_limits<double>::infinity(), gx_max = -gx_min;
  double gy_min = gx_min, gy_max = -gx_min;

  for (std::size_t t = 0; t < count; ++t) {
    const auto& tri = mesh.triangles[t];
    if (tri[0] >= mesh.vertices.size() || tri[1] >= mesh.vertices.size() || tri[2] >= mesh.vertices.size()) {
      triangles_[t] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
      kind[t] = 2;
      continue;
    }
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>() - origin_;
    const Eigen::Vector3d b = mesh.vertices[tri[1]].cast<double>() - origin_;
    const Eigen::Vector3d c = mesh.vertices[tri[2]].cast<double>() - origin_;
    triangles_[t] = {a, b - a, c - a};
    if (!a.allFinite() || !b.allFinite() || !c.allFinite()) {
      kind[t] = 2;
      continue;
    }
    if (a.z() <= kMinDepth || b.z() <= kMinDepth || c.z() <= kMinDepth) {
      kind[t] = 1;
      continue;
    }
    const double ax = a.x() / a.z(), ay = a.y() / a.z();
    const double bx = b.x() / b.z(), by = b.y() / b.z();
    const double cx = c.x() / c.z(), cy = c.y() / c.z();
    Bounds& bd = bounds[t];
    bd.x_min = std::min({ax, bx, cx}) - kBoundsPad;
    bd.x_max = std::max({ax, bx, cx}) + kBoundsPad;
    bd.y_min = std::min({ay, by, cy}) - kBoundsPad;
    bd.y_max = std::max({ay, by, cy}) + kBoundsPad;
    // Too big for the grid at the base cell size: tested for every ray, and
    // kept out of the grid's extent.
    if (((bd.x_max - bd.x_min) / cell_ + 1.0) * ((bd.y_max - bd.y_min) / cell_ + 1.0) >
        static_cast<double>(kMaxCellsPerTriangle)) {
      kind[t] = 1;
      continue;
    }
    gx_min = std::min(gx_min, bd.x_min);
    gx_max = std::max(gx_max, bd.x_max);
    gy_min = std::min(gy_min, bd.y_min);
    gy_max = std::max(gy_max, bd.y_max);
  }

  if (gx_min <= gx_max) {
    // Cells grow when the projection is too wide for kMaxGridSide cells a
    // side, or would need more than kCellsPerTriangle cells per
    // triangle in all (a few small triangles spread over a wide view).
    const double span = std::max(gx_max - gx_min, gy_max - gy_min);
    cell_ = std::max(cell_, span / static_cast<double>(kMaxGridSide - 1));
    const double max_cells =
        std::max(static_cast<double>(kMinCellBudget), kCellsPerTriangle * static_cast<double>(count));
    const double cells = ((gx_max - gx_min) / cell_ + 1.0) * ((gy_max - gy_min) / cell_ + 1.0);
    if (cells > max_cells) cell_ *= std::sqrt(cells / max_cells);
    x0_ = gx_min;
    y0_ = gy_min;
    nx_ = std::min<std::int64_t>(kMaxGridSide, static_cast<std::int64_t>((gx_max - gx_min) / cell_) + 1);
    ny_ = std::min<std::int64_t>(kMaxGridSide, static_cast<std::int64_t>((gy_max - gy_min) / cell_) + 1);
  }
  const auto cell_x = [&](double x) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x - x0_) / cell_)), 0, nx_ - 1);
  };
  const auto cell_y = [&](double y) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((y - y0_) / cell_)), 0, ny_ - 1);
  };

  // Counting pass, then the fill: CSR lists per cell.
  cell_start_.assign(static_cast<std::size_t>(nx_ * ny_) + 1, 0);
  std::vector<std::array<std::int32_t, 4>> ranges(count);
  for (std::size_t t = 0; t < count; ++t) {
    if (kind[t] == 2) continue;
    if (kind[t] == 0) {
      const Bounds& bd = bounds[t];
      const std::int64_t ix0 = cell_x(bd.x_min), ix1 = cell_x(bd.x_max);
      const std::int64_t iy0 = cell_y(bd.y_min), iy1 = cell_y(bd.y_max);
      if ((ix1 - ix0 + 1) * (iy1 - iy0 + 1) > kMaxCellsPerTriangle) {
        kind[t] = 1;
      } else {
        ranges[t] = {static_cast<std::int32_t>(ix0), static_cast<std::int32_t>(ix1), static_cast<std::int32_t>(iy0),
                     static_cast<std::int32_t>(iy1)};
        for (std::int64_t iy = iy0; iy <= iy1; ++iy) {
          for (std::int64_t ix = ix0; ix <= ix1; ++ix) ++cell_start_[static_cast<std::size_t>(iy * nx_ + ix) + 1];
        }
      }
    }
    if (kind[t] == 1) always_.push_back(static_cast<std::uint32_t>(t));
  }
  for (std::size_t i = 1; i < cell_start_.size(); ++i) cell_start_[i] += cell_start_[i - 1];
  cell_items_.resize(cell_start_.back());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t t = 0; t < count; ++t) {
    if (kind[t] != 0) continue;
    const auto& r = ranges[t];
    for (std::int64_t iy = r[2]; iy <= r[3]; ++iy) {
      for (std::int64_t ix = r[0]; ix <= r[1]; ++ix) {
        cell_items_[fill[static_cast<std::size_t>(iy * nx_ + ix)]++] = static_cast<std::uint32_t>(t);
      }
    }
  }
}

void RayCaster::test(std::uint32_t index, const Eigen::Vector3d& dir, double& best_t, std::uint32_t& best_index) const {
  // Moller-Trumbore with the ray starting at the origin (tvec = -v0).
  const Triangle& tri = triangles_[index];
  const Eigen::Vector3d pvec = dir.cross(tri.e2);
  const double det = tri.e1.dot(pvec);
  if (det == 0.0 || !std::isfinite(det)) return;
  const double inv_det = 1.0 / det;
  const Eigen::Vector3d tvec = -tri.v0;
  const double u = tvec.dot(pvec) * inv_det;
  if (u < 0.0 || u > 1.0) return;
  const Eigen::Vector3d qvec = tvec.cross(tri.e1);
  const double v = dir.dot(qvec) * inv_det;
  if (v < 0.0 || u + v > 1.0) return;
  const double t = tri.e2.dot(qvec) * inv_det;
  if (!(t > kMinDistance)) return;
  if (t < best_t || (t == best_t && index < best_index)) {
    best_t = t;
    best_index = index;
  }
}

std::optional<RayHit> RayCaster::cast(const Eigen::Vector3d& direction) const {
  const double norm = direction.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return std::nullopt;
  const Eigen::Vector3d dir = direction / norm;
  double best_t = std::numeric_limits<double>::infinity();
  std::uint32_t best_index = std::numeric_limits<std::uint32_t>::max();

  if (dir.z() > 0.0) {
    if (nx_ > 0) {
      const double px = (dir.x() / dir.z() - x0_) / cell_;
      const double py = (dir.y() / dir.z() - y0_) / cell_;
      if (px >= 0.0 && py >= 0.0 && px < static_cast<double>(nx_) && py < static_cast<double>(ny_)) {
        const std::size_t cell =
            static_cast<std::size_t>(static_cast<std::int64_t>(py) * nx_ + static_cast<std::int64_t>(px));
        for (std::uint32_t i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) {
          test(cell_items_[i], dir, best_t, best_index);
        }
      }
    }
    for (std::uint32_t index : always_) test(index, dir, best_t, best_index);
  } else {
    // Backwards (or sideways): only triangles reaching behind the origin's
    // z plane can be hit, but a full scan is simplest and rare.
    for (std::uint32_t index = 0; index < triangles_.size(); ++index) test(index, dir, best_t, best_index);
  }
  if (best_index == std::numeric_limits<std::uint32_t>::max()) return std::nullopt;
  return RayHit{best_t, origin_ + best_t * dir, best_index};
}

}  // namespace sparseface
