#include "geometry/cell_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sparseface {

void CellGrid::build(std::span<const Eigen::Vector3f> points, float cell_size) {
  points_ = points;
  cols_ = rows_ = 0;
  inverse_cell_ = 1.0f / cell_size;
  int min_c = std::numeric_limits<int>::max(), min_r = min_c, max_c = std::numeric_limits<int>::min(), max_r = max_c;
  auto cell_of = [&](const Eigen::Vector3f& p, int& c, int& r) {
    // The same arithmetic as nearest(), so a point and a query at its place agree on the cell.
    const float scale = inverse_cell_ / p.z();
    c = static_cast<int>(std::floor(p.x() * scale));
    r = static_cast<int>(std::floor(p.y() * scale));
  };
  for (const Eigen::Vector3f& p : points) {
    if (!(p.z() > 0.0f)) continue;
    int c = 0, r = 0;
    cell_of(p, c, r);
    min_c = std::min(min_c, c);
    max_c = std::max(max_c, c);
    min_r = std::min(min_r, r);
    max_r = std::max(max_r, r);
  }
  if (min_c > max_c || max_c - min_c >= kMaxCells || max_r - min_r >= kMaxCells) return;
  col0_ = min_c;
  row0_ = min_r;
  cols_ = max_c - min_c + 1;
  rows_ = max_r - min_r + 1;
  // Counting sort of the points by cell.
  start_.assign(static_cast<std::size_t>(cols_) * rows_ + 1, 0);
  index_.resize(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (!(p.z() > 0.0f)) continue;
    int c = 0, r = 0;
    cell_of(p, c, r);
    ++start_[static_cast<std::size_t>(r - row0_) * cols_ + (c - col0_) + 1];
  }
  for (std::size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
  std::vector<std::uint32_t> cursor(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!(p.z() > 0.0f)) continue;
    int c = 0, r = 0;
    cell_of(p, c, r);
    index_[cursor[static_cast<std::size_t>(r - row0_) * cols_ + (c - col0_)]++] = static_cast<std::uint32_t>(i);
  }
}

std::optional<Neighbor> CellGrid::nearest(const Eigen::Vector3f& query, int radius) const {
  if (cols_ == 0 || !(query.z() > 0.0f)) return std::nullopt;
  const float scale = inverse_cell_ / query.z();
  const int c = static_cast<int>(std::floor(query.x() * scale)) - col0_;
  const int r = static_cast<int>(std::floor(query.y() * scale)) - row0_;
  const int c0 = std::max(c - radius, 0), c1 = std::min(c + radius, cols_ - 1);
  const int r0 = std::max(r - radius, 0), r1 = std::min(r + radius, rows_ - 1);
  if (c0 > c1 || r0 > r1) return std::nullopt;  // the window misses the grid
  float best = std::numeric_limits<float>::infinity();
  std::uint32_t best_k = 0;
  for (int row = r0; row <= r1; ++row) {
    const std::size_t base = static_cast<std::size_t>(row) * cols_;
    for (std::uint32_t k = start_[base + c0]; k < start_[base + c1 + 1]; ++k) {
      const float d = (points_[index_[k]] - query).squaredNorm();
      if (d < best) {
        best = d;
        best_k = k;
      }
    }
  }
  if (best == std::numeric_limits<float>::infinity()) return std::nullopt;
  return Neighbor{index_[best_k], best};
}

}  // namespace sparseface
