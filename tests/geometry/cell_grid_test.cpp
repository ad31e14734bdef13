// The cell grid's nearest point against brute force over the same window,
// and against the KD-tree for queries on the surface.
#include "geometry/cell_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace sparseface {
namespace {

// One point per 0.0125 cell on a wavy surface about 300 mm away, as a sparse frame samples a face.
std::vector<Eigen::Vector3f> sparse_surface(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> points;
  for (int r = -20; r < 20; ++r) {
    for (int c = -16; c < 16; ++c) {
      const float x = (static_cast<float>(c) + u(rng)) * kSparseCellSize,
                  y = (static_cast<float>(r) + u(rng)) * kSparseCellSize;
      const float z = 300.0f + 10.0f * std::sin(20.0f * x) * std::cos(15.0f * y);
      points.push_back({x * z, y * z, z});
    }
  }
  return points;
}

TEST(CellGrid, NearestIsTheBruteForceNearestOfTheWindow) {
  std::mt19937 rng(11);
  const std::vector<Eigen::Vector3f> points = sparse_surface(rng);
  CellGrid grid;
  grid.build(points);
  ASSERT_FALSE(grid.empty());
  std::normal_distribution<float> g(0.0f, 3.0f);
  for (int radius : {0, 1, 2}) {
    for (int q = 0; q < 500; ++q) {
      const Eigen::Vector3f query = points[rng() % points.size()] + Eigen::Vector3f(g(rng), g(rng), g(rng));
      const int qc = static_cast<int>(std::floor(query.x() / query.z() / kSparseCellSize));
      const int qr = static_cast<int>(std::floor(query.y() / query.z() / kSparseCellSize));
      float best = std::numeric_limits<float>::infinity();
      for (const Eigen::Vector3f& p : points) {
        const int pc = static_cast<int>(std::floor(p.x() / p.z() / kSparseCellSize));
        const int pr = static_cast<int>(std::floor(p.y() / p.z() / kSparseCellSize));
        if (std::abs(pc - qc) <= radius && std::abs(pr - qr) <= radius)
          best = std::min(best, (p - query).squaredNorm());
      }
      const std::optional<Neighbor> n = grid.nearest(query, radius);
      if (best == std::numeric_limits<float>::infinity()) {
        EXPECT_FALSE(n.has_value());
      } else {
        ASSERT_TRUE(n.has_value());
        EXPECT_EQ(n->distance_sq, best);
      }
    }
  }
}

TEST(CellGrid, OnTheSurfaceItAgreesWithTheKdTree) {
  std::mt19937 rng(5);
  const std::vector<Eigen::Vector3f> points = sparse_surface(rng);
  CellGrid grid;
  grid.build(points);
  const KdTree tree(points);
  std::normal_distribution<float> g(0.0f, 0.5f);
  int same = 0;
  const int queries = 1000;
  for (int q = 0; q < queries; ++q) {
    const Eigen::Vector3f query = points[rng() % points.size()] + Eigen::Vector3f(g(rng), g(rng), g(rng));
    const auto a = grid.nearest(query, 1);
    const auto b = tree.nearest(query);
    ASSERT_TRUE(a && b);
    same += a->index == b->index ? 1 : 0;
  }
  EXPECT_GT(same, queries * 99 / 100);
}

TEST(CellGrid, OutOfReachQueriesFindNothing) {
  std::mt19937 rng(2);
  const std::vector<Eigen::Vector3f> points = sparse_surface(rng);
  CellGrid grid;
  grid.build(points);
  EXPECT_FALSE(grid.nearest({0, 0, -5}, 1).has_value());
  EXPECT_FALSE(grid.nearest({3000, 0, 300}, 1).has_value());
  CellGrid empty;
  empty.build({});
  EXPECT_TRUE(empty.empty());
  EXPECT_FALSE(empty.nearest({0, 0, 300}, 1).has_value());
}

}  // namespace
}  // namespace sparseface
