// KdTree against brute force on random clouds.
#include "geometry/kdtree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

namespace sparseface {
namespace {

std::vector<Eigen::Vector3f> random_cloud(std::size_t n, std::mt19937& rng) {
  // A face-sized box at face distance.
  std::uniform_real_distribution<float> xy(-80.0f, 80.0f), z(250.0f, 350.0f);
  std::vector<Eigen::Vector3f> points(n);
  for (Eigen::Vector3f& p : points) p = {xy(rng), xy(rng), z(rng)};
  return points;
}

// Queries inside the cloud's box and some well outside it.
std::vector<Eigen::Vector3f> random_queries(std::size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> xy(-120.0f, 120.0f), z(200.0f, 400.0f);
  std::vector<Eigen::Vector3f> queries(n);
  for (Eigen::Vector3f& q : queries) q = {xy(rng), xy(rng), z(rng)};
  return queries;
}

// Squared distance in the same float arithmetic as nanoflann's L2_Simple.
float distance_sq(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  float sum = 0.0f;
  for (int d = 0; d < 3; ++d) {
    const float diff = a[d] - b[d];
    sum += diff * diff;
  }
  return sum;
}

std::vector<Neighbor> brute_force_sorted(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& q) {
  std::vector<Neighbor> all(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) all[i] = {static_cast<std::uint32_t>(i), distance_sq(q, points[i])};
  std::sort(all.begin(), all.end(), [](const Neighbor& a, const Neighbor& b) {
    return a.distance_sq < b.distance_sq || (a.distance_sq == b.distance_sq && a.index < b.index);
  });
  return all;
}

class KdTreeVsBruteForce : public ::testing::TestWithParam<std::size_t> {};

TEST_P(KdTreeVsBruteForce, KnnMatches) {
  const std::size_t n = GetParam();
  std::mt19937 rng(static_cast<std::uint32_t>(1000 + n));
  const std::vector<Eigen::Vector3f> points = random_cloud(n, rng);
  const KdTree tree(points);
  ASSERT_EQ(tree.size(), n);

  std::vector<std::uint32_t> indices(40);
  std::vector<float> distances(40);
  for (const Eigen::Vector3f& q : random_queries(n > 10000 ? 60 : 150, rng)) {
    const std::vector<Neighbor> truth = brute_force_sorted(points, q);
    for (const std::size_t k : {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{40}}) {
      const std::size_t found = tree.knn(q, std::span(indices).first(k), std::span(distances).first(k));
      ASSERT_EQ(found, std::min(k, n));
      for (std::size_t j = 0; j < found; ++j) {
        // Same arithmetic, so the distances agree exactly; the indices agree
        // too since random floats leave no ties.
        EXPECT_EQ(distances[j], truth[j].distance_sq) << "n=" << n << " k=" << k << " j=" << j;
        EXPECT_EQ(indices[j], truth[j].index) << "n=" << n << " k=" << k << " j=" << j;
      }
    }
    const std::optional<Neighbor> nearest = tree.nearest(q);
    ASSERT_TRUE(nearest.has_value());
    EXPECT_EQ(nearest->index, truth[0].index);
    EXPECT_EQ(nearest->distance_sq, truth[0].distance_sq);
  }
}

TEST_P(KdTreeVsBruteForce, RadiusMatches) {
  const std::size_t n = GetParam();
  std::mt19937 rng(static_cast<std::uint32_t>(2000 + n));
  const std::vector<Eigen::Vector3f> points = random_cloud(n, rng);
  const KdTree tree(points);
  std::uniform_real_distribution<float> radius_mm(0.5f, 60.0f);

  std::vector<Neighbor> found;
  for (const Eigen::Vector3f& q : random_queries(n > 10000 ? 60 : 150, rng)) {
    const float radius = radius_mm(rng);
    std::vector<Neighbor> truth = brute_force_sorted(points, q);
    std::erase_if(truth, [&](const Neighbor& nb) { return nb.distance_sq > radius * radius; });

    ASSERT_EQ(tree.radius_search(q, radius, found), truth.size()) << "n=" << n;
    ASSERT_EQ(found.size(), truth.size());
    for (std::size_t j = 0; j < truth.size(); ++j) {
      EXPECT_EQ(found[j].index, truth[j].index);
      EXPECT_EQ(found[j].distance_sq, truth[j].distance_sq);
    }

    // Unsorted: the same set.
    tree.radius_search(q, radius, found, /*sorted=*/false);
    std::sort(found.begin(), found.end(), [](const Neighbor& a, const Neighbor& b) { return a.index < b.index; });
    std::sort(truth.begin(), truth.end(), [](const Neighbor& a, const Neighbor& b) { return a.index < b.index; });
    ASSERT_EQ(found.size(), truth.size());
    for (std::size_t j = 0; j < truth.size(); ++j) EXPECT_EQ(found[j].index, truth[j].index);
  }
}

INSTANTIATE_TEST_SUITE_P(CloudSizes, KdTreeVsBruteForce, ::testing::Values(1, 2, 3, 11, 1000, 35000));

TEST(KdTree, EmptyTreeFindsNothing) {
  const KdTree empty;
  std::vector<std::uint32_t> indices(3);
  std::vector<float> distances(3);
  std::vector<Neighbor> found{{1, 1.0f}};
  EXPECT_EQ(empty.knn({0, 0, 0}, indices, distances), 0u);
  EXPECT_EQ(empty.radius_search({0, 0, 0}, 10.0f, found), 0u);
  EXPECT_TRUE(found.empty());
  EXPECT_FALSE(empty.nearest({0, 0, 0}).has_value());

  const std::vector<Eigen::Vector3f> none;
  const KdTree built_on_nothing(none);
  EXPECT_FALSE(built_on_nothing.nearest({0, 0, 0}).has_value());
}

TEST(KdTree, RadiusIsInclusiveAndPointsOnTheQueryAreFound) {
  const std::vector<Eigen::Vector3f> points{{0, 0, 0}, {3, 0, 0}, {0, 4, 0}, {0, 0, 5.5f}};
  const KdTree tree(points);
  std::vector<Neighbor> found;
  ASSERT_EQ(tree.radius_search({0, 0, 0}, 4.0f, found), 3u);
  EXPECT_EQ(found[0].index, 0u);
  EXPECT_EQ(found[0].distance_sq, 0.0f);
  EXPECT_EQ(found[1].index, 1u);
  EXPECT_EQ(found[2].index, 2u);  // exactly on the sphere: included
  EXPECT_EQ(found[2].distance_sq, 16.0f);
  EXPECT_EQ(tree.radius_search({0, 0, 0}, -1.0f, found), 0u);
}

TEST(KdTree, DuplicatePointsAreAllReturned) {
  const std::vector<Eigen::Vector3f> points(5, Eigen::Vector3f(1, 2, 3));
  const KdTree tree(points);
  std::vector<Neighbor> found;
  ASSERT_EQ(tree.radius_search({1, 2, 3}, 0.0f, found), 5u);
  for (std::uint32_t i = 0; i < 5; ++i) EXPECT_EQ(found[i].index, i);  // ties sorted by index
}

TEST(KdTree, ZeroSizedBuffersAskForNothing) {
  const std::vector<Eigen::Vector3f> points{{0, 0, 0}};
  const KdTree tree(points);
  std::vector<std::uint32_t> indices(4);
  std::vector<float> distances;  // k = min of the two sizes = 0
  EXPECT_EQ(tree.knn({0, 0, 0}, indices, distances), 0u);
}

TEST(KdTree, MovedTreeStillAnswersAndRebuildFollowsNewPoints) {
  std::vector<Eigen::Vector3f> a{{0, 0, 0}, {10, 0, 0}};
  std::vector<Eigen::Vector3f> b{{0, 0, 100}};
  KdTree tree(a);
  KdTree moved = std::move(tree);
  ASSERT_TRUE(moved.nearest({9, 0, 0}).has_value());
  EXPECT_EQ(moved.nearest({9, 0, 0})->index, 1u);
  moved.build(b);
  EXPECT_EQ(moved.size(), 1u);
  EXPECT_EQ(moved.nearest({9, 0, 0})->distance_sq, 81.0f + 10000.0f);
}

TEST(KdTree, ReusedRadiusBufferDoesNotGrowOnceWarm) {
  std::mt19937 rng(7);
  const std::vector<Eigen::Vector3f> points = random_cloud(1000, rng);
  const KdTree tree(points);
  std::vector<Neighbor> found;
  found.reserve(points.size());
  const Neighbor* storage = found.data();
  for (const Eigen::Vector3f& q : random_queries(50, rng)) {
    tree.radius_search(q, 50.0f, found);
    EXPECT_EQ(found.data(), storage);  // no reallocation
  }
}

}  // namespace
}  // namespace sparseface
