#include "geometry/kdtree.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace sparseface {
namespace {

// nanoflann reads points through an adaptor; this one reads the borrowed span.
struct SpanAdaptor {
  std::span<const Eigen::Vector3f> points;

  std::size_t kdtree_get_point_count() const { return points.size(); }
  float kdtree_get_pt(std::size_t index, std::size_t dim) const {
    return points[index][static_cast<Eigen::Index>(dim)];
  }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox& /*unused*/) const {
    return false;  // let nanoflann compute it
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, SpanAdaptor>, SpanAdaptor, 3,
                                                 std::uint32_t>;

// nanoflann's own radius result set appends std::pairs to a vector it owns
// the type of; this one appends Neighbors to the caller's vector instead.
class RadiusCollector {
 public:
  RadiusCollector(float radius_sq, std::vector<Neighbor>& out)
      // The tree keeps candidates with dist < worstDist(); one ulp above r^2
      // makes that "dist <= r^2", the usual meaning of "within the radius".
      : limit_(std::nextafter(radius_sq, std::numeric_limits<float>::infinity())), out_(out) {}

  std::size_t size() const { return out_.size(); }
  bool full() const { return true; }
  float worstDist() const { return limit_; }
  bool addPoint(float distance_sq, std::uint32_t index) {
    if (distance_sq < limit_) out_.push_back({index, distance_sq});
    return true;  // keep searching
  }

 private:
  float limit_;
  std::vector<Neighbor>& out_;
};

constexpr std::size_t kLeafSize = 10;  // nanoflann's default; fine for 3-D

}  // namespace

// The adaptor lives next to the tree at a fixed heap address because
// nanoflann keeps a reference to it; that also keeps KdTree movable.
struct KdTree::Index {
  explicit Index(std::span<const Eigen::Vector3f> points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {}

  SpanAdaptor adaptor;
  Tree tree;
};

KdTree::KdTree() = default;
KdTree::KdTree(std::span<const Eigen::Vector3f> points) { build(points); }
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

void KdTree::build(std::span<const Eigen::Vector3f> points) {
  points_ = points;
  index_.reset();
  // nanoflann cannot build over zero points; an empty tree simply has no index.
  if (!points.empty()) index_ = std::make_unique<Index>(points);
}

std::size_t KdTree::knn(const Eigen::Vector3f& query, std::span<std::uint32_t> indices,
                        std::span<float> distances_sq) const {
  const std::size_t k = std::min(indices.size(), distances_sq.size());
  if (!index_ || k == 0) return 0;
  nanoflann::KNNResultSet<float, std::uint32_t> result(k);
  result.init(indices.data(), distances_sq.data());
  index_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  return result.size();
}

std::size_t KdTree::radius_search(const Eigen::Vector3f& query, float radius, std::vector<Neighbor>& out,
                                  bool sorted) const {
  out.clear();
  if (!index_ || !(radius >= 0.0f)) return 0;
  RadiusCollector collector(radius * radius, out);
  index_->tree.findNeighbors(collector, query.data(), nanoflann::SearchParams());
  if (sorted) {
    // Ties broken by index so that the order is fully determined.
    std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) {
      return a.distance_sq < b.distance_sq || (a.distance_sq == b.distance_sq && a.index < b.index);
    });
  }
  return out.size();
}

std::optional<Neighbor> KdTree::nearest(const Eigen::Vector3f& query) const {
  Neighbor best;
  if (knn(query, std::span(&best.index, 1), std::span(&best.distance_sq, 1)) == 0) return std::nullopt;
  return best;
}

}  // namespace sparseface
