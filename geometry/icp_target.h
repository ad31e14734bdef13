// The target of an ICP alignment, prepared once: its points, a KD-tree over
// them, their image-cell grid (cell_grid.h) and (for point-to-plane) their
// normals. A 6-frame sequence registers
// five frames to one reference, so the reference is prepared once and reused
// by every alignment against it.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <vector>

#include "common/result.h"
#include "geometry/cell_grid.h"
#include "geometry/kdtree.h"
#include "geometry/normals.h"
#include "frames/sparse_frame.h"

namespace sparseface {

class IcpTarget {
 public:
  // Reserves room for a full SparseFrame so that preparing again does not
  // grow the point and normal buffers (the KD-tree's nodes still allocate).
  IcpTarget();
  IcpTarget(IcpTarget&&) noexcept = default;
  IcpTarget& operator=(IcpTarget&&) noexcept = default;
  IcpTarget(const IcpTarget&) = delete;
  IcpTarget& operator=(const IcpTarget&) = delete;

  // Copies the points, builds the tree and, when asked, the normals from the
  // k nearest neighbours. Errors (the target is left unprepared): a frame that
  // fails check(), fewer than 3 points, more than kSparseFrameCapacity points,
  // a non-finite point.
  Status prepare(const SparseFrame& frame, bool with_normals = true, std::size_t normal_neighbors = kNormalNeighbors);
  Status prepare(std::span<const Eigen::Vector3f> points, bool with_normals = true,
                 std::size_t normal_neighbors = kNormalNeighbors);

  bool prepared() const { return prepared_; }
  bool has_normals() const { return prepared_ && !normals_.empty(); }
  std::size_t size() const { return points_.size(); }
  std::span<const Eigen::Vector3f> points() const { return points_; }
  std::span<const Eigen::Vector3f> normals() const { return normals_; }
  const KdTree& tree() const { return tree_; }
  const CellGrid& grid() const { return grid_; }
  const Eigen::Vector3d& centroid() const { return centroid_; }

 private:
  std::vector<Eigen::Vector3f> points_;
  std::vector<Eigen::Vector3f> normals_;
  KdTree tree_;    // borrows points_ (a vector's buffer keeps its address when the vector moves)
  CellGrid grid_;  // borrows points_ too
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  bool prepared_ = false;
};

}  // namespace sparseface
