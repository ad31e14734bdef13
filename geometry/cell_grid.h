// Projective correspondence search over a sparse frame's image cells.
//
// A sparse frame keeps at most about one point per square image cell
// (0.0125 x 0.0125 in normalised image units, synth/sparse.h), so the points
// that project near a query's image position are a handful in the
// neighbouring cells. Looking only there answers a nearest-point query with
// ~9 distance computations instead of a KD-tree descent. It is exact within
// the window and approximate beyond it: a query far from the surface (a
// coarse initial guess) may have its true nearest point outside the window.
// So the KD-tree stays the protocol baseline's search, and this one serves
// refinement from a close start (after DRNet).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "geometry/kdtree.h"

namespace sparseface {

inline constexpr float kSparseCellSize = 0.0125f;  // PROTOCOLS.md's sampling cell

class CellGrid {
 public:
  // Allocates the cell table (points borrowed, as KdTree does). Points with
  // z <= 0 are in no cell. A frame whose cells span more than kMaxCells per
  // side (not a sparse face frame) leaves the grid empty.
  void build(std::span<const Eigen::Vector3f> points, float cell_size = kSparseCellSize);
  bool empty() const { return cols_ == 0; }

  // The nearest point among those in the (2 radius + 1)^2 cells around the
  // query's cell, or nothing. Allocates nothing.
  std::optional<Neighbor> nearest(const Eigen::Vector3f& query, int radius) const;

  static constexpr int kMaxCells = 1024;

 private:
  std::span<const Eigen::Vector3f> points_;
  float inverse_cell_ = 0.0f;
  int col0_ = 0, row0_ = 0, cols_ = 0, rows_ = 0;
  std::vector<std::uint32_t> start_;  // points of cell c: index_[start_[c] .. start_[c + 1])
  std::vector<std::uint32_t> index_;
};

}  // namespace sparseface
