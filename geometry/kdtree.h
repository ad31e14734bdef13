// Nearest-neighbour queries over a 3-D point set (a KD-tree from nanoflann):
// correspondences for ICP, the radius denoise of fusion, nearest points for
// evaluation.
//
// Ownership: the tree BORROWS the points. It keeps a span, not a copy, so the
// caller keeps the points alive, at the same address and unmodified, for as
// long as the tree answers queries; after changing them, call build() again.
// Borrowing lets a stage index a frame or a fused cloud it already holds
// without copying it each time.
//
// Points must be finite (a NaN would poison the tree's bounding boxes); the
// frame boundary (check() in sparse_frame.h) guarantees that for frames.
//
// build() allocates (the tree's nodes); the queries do not: k-nearest writes
// into caller buffers, radius search into a caller vector whose capacity it
// reuses. Queries are const and may run from several threads at once.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace sparseface {

struct Neighbor {
  std::uint32_t index = 0;   // into the points the tree was built on
  float distance_sq = 0.0f;  // squared Euclidean distance to the query, mm^2
};

class KdTree {
 public:
  // An empty tree: every query finds nothing.
  KdTree();
  explicit KdTree(std::span<const Eigen::Vector3f> points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  // (Re)builds the tree over `points` (borrowed, see above).
  void build(std::span<const Eigen::Vector3f> points);

  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  std::span<const Eigen::Vector3f> points() const { return points_; }

  // The k = min(indices.size(), distances_sq.size()) nearest points, nearest
  // first, written to the front of both buffers. Returns how many were
  // written: k, or size() if the tree holds fewer points.
  std::size_t knn(const Eigen::Vector3f& query, std::span<std::uint32_t> indices, std::span<float> distances_sq) const;

  // Every point with squared distance <= radius^2, sorted nearest first when
  // `sorted` (unsorted is cheaper when the caller only counts or averages).
  // Clears `out` first; it allocates only when a query finds more points than
  // out.capacity(), so a reused vector stops allocating after warm-up.
  // Returns out.size().
  std::size_t radius_search(const Eigen::Vector3f& query, float radius, std::vector<Neighbor>& out,
                            bool sorted = true) const;

  // The nearest point, or nothing for an empty tree.
  std::optional<Neighbor> nearest(const Eigen::Vector3f& query) const;

 private:
  struct Index;  // nanoflann's tree and its adaptor, kept out of this header
  std::span<const Eigen::Vector3f> points_;
  std::unique_ptr<Index> index_;
};

}  // namespace sparseface
