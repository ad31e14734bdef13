// The simulator's ray caster against brute-force Moller-Trumbore over every
// triangle, on a real face mesh from several origins, and its speed.
#include "capture/sim/ray_caster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "synth/face_model.h"
#include "common/random.h"
#include "synth/synthesizer.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

using testing::face_model;

RenderMesh face_mesh(std::uint64_t identity_seed, double yaw_deg = 0.0) {
  const FaceSynthesizer synth(face_model());
  ScanSpec spec;
  spec.identity_seed = identity_seed;
  RenderMesh mesh = synth.prepare(spec).mesh;
  HeadPose pose;
  pose.euler.yaw = yaw_deg;
  const Eigen::Matrix3f r = pose.rotation().matrix().cast<float>();
  const Eigen::Vector3f pivot = kPosePivot.cast<float>();
  for (Eigen::Vector3f& v : mesh.vertices) v = r * (v - pivot) + pivot;
  return mesh;
}

// Unoptimised sanitizer builds run the brute force far slower: fewer rays there.
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
constexpr int kRayDivisor = 1;
#else
constexpr int kRayDivisor = 20;
#endif

// The reference: textbook Moller-Trumbore over all triangles, nearest t > 0,
// ties to the lower index.
struct BruteHit {
  double distance;
  std::uint32_t triangle;
};
std::optional<BruteHit> brute_force(const RenderMesh& mesh, const Eigen::Vector3d& origin,
                                    const Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = direction.normalized();
  std::optional<BruteHit> best;
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d v0 = mesh.vertices[tri[0]].cast<double>() - origin;
    const Eigen::Vector3d e1 = mesh.vertices[tri[1]].cast<double>() - origin - v0;
    const Eigen::Vector3d e2 = mesh.vertices[tri[2]].cast<double>() - origin - v0;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (det == 0.0) continue;
    const Eigen::Vector3d s = -v0;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double dist = e2.dot(q) / det;
    if (!(dist > 1e-9)) continue;
    if (!best || dist < best->distance) best = BruteHit{dist, t};
  }
  return best;
}

void bounds(const RenderMesh& mesh, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
}

// Random rays from `origin`: most aimed at points in the mesh's bounding
// box (hits, misses at the silhouette, grazing), the rest in any direction.
void expect_matches_brute_force(const RenderMesh& mesh, const Eigen::Vector3d& origin, std::uint64_t seed, int rays) {
  rays = std::max(50, rays / kRayDivisor);
  const RayCaster caster(mesh, origin);
  Eigen::Vector3d lo, hi;
  bounds(mesh, lo, hi);
  ProtocolRng rng(seed);
  int hits = 0, other_triangle = 0;
  for (int i = 0; i < rays; ++i) {
    Eigen::Vector3d dir;
    if (i % 10 != 0) {
      const Eigen::Vector3d target(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()),
                                   rng.uniform(lo.z(), hi.z()));
      dir = target - origin;
    } else {
      dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    }
    const auto got = caster.cast(dir);
    const auto want = brute_force(mesh, origin, dir);
    ASSERT_EQ(got.has_value(), want.has_value()) << "ray " << i;
    if (!got) continue;
    ++hits;
    ASSERT_NEAR(got->distance, want->distance, 1e-9) << "ray " << i;
    const Eigen::Vector3d expected_point = origin + want->distance * dir.normalized();
    ASSERT_LT((got->point - expected_point).norm(), 1e-9);
    // Different triangles only on a shared edge, at the same distance.
    if (got->triangle != want->triangle) ++other_triangle;
  }
  EXPECT_GT(hits, rays / 4);
  EXPECT_LE(other_triangle, rays / 1000);
}

TEST(RayCaster, MatchesBruteForceOnAFaceFromTheCamera) {
  const RenderMesh mesh = face_mesh(1'000'000);
  ASSERT_GT(mesh.triangles.size(), 10000u);
  expect_matches_brute_force(mesh, Eigen::Vector3d::Zero(), 1, 3000);
}

TEST(RayCaster, MatchesBruteForceFromTheProjectorAndObliqueOrigins) {
  const RenderMesh mesh = face_mesh(1'000'001, 35.0);
  expect_matches_brute_force(mesh, Eigen::Vector3d(25.0, 0.0, 0.0), 2, 2000);
  expect_matches_brute_force(mesh, Eigen::Vector3d(-120.0, 60.0, 150.0), 3, 2000);
  // From inside the mesh's depth range: triangles on both sides of the
  // origin's z plane (unbounded projections) and backward rays.
  expect_matches_brute_force(mesh, Eigen::Vector3d(0.0, 0.0, 300.0), 4, 2000);
}

TEST(RayCaster, DistanceIsAlongTheUnitDirection) {
  RenderMesh mesh;
  mesh.vertices = {{-10.f, -10.f, 100.f}, {10.f, -10.f, 100.f}, {0.f, 10.f, 100.f}};
  mesh.triangles = {{0, 1, 2}};
  mesh.surface = {Surface::kFace};
  const RayCaster caster(mesh, Eigen::Vector3d::Zero());
  for (double scale : {1e-3, 1.0, 250.0}) {
    const auto hit = caster.cast(Eigen::Vector3d(0.0, 0.0, scale));
    ASSERT_TRUE(hit);
    EXPECT_DOUBLE_EQ(hit->distance, 100.0);
    EXPECT_EQ(hit->triangle, 0u);
  }
  const auto oblique = caster.cast(Eigen::Vector3d(0.05, 0.0, 1.0));
  ASSERT_TRUE(oblique);
  EXPECT_NEAR(oblique->distance, 100.0 * std::sqrt(1.0 + 0.05 * 0.05), 1e-9);
  EXPECT_NEAR(oblique->point.x(), 5.0, 1e-9);
  // Back faces count: the same triangle from behind.
  const RayCaster behind(mesh, Eigen::Vector3d(0.0, 0.0, 200.0));
  const auto back = behind.cast(Eigen::Vector3d(0.0, 0.0, -1.0));
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->distance, 100.0, 1e-9);
  EXPECT_FALSE(caster.cast(Eigen::Vector3d(0.0, 0.0, -1.0)));
  EXPECT_FALSE(caster.cast(Eigen::Vector3d(1.0, 0.0, 1.0)));
  EXPECT_FALSE(caster.cast(Eigen::Vector3d::Zero()));
  EXPECT_FALSE(caster.cast(Eigen::Vector3d(std::nan(""), 0.0, 1.0)));
  const RayCaster empty(RenderMesh{}, Eigen::Vector3d::Zero());
  EXPECT_FALSE(empty.cast(Eigen::Vector3d(0.0, 0.0, 1.0)));
}

TEST(RayCaster, NearestOfStackedTrianglesAndHugeTriangles) {
  // A huge plane (two triangles spanning most of the grid) behind a small
  // triangle: the small one wins where it covers, the plane elsewhere.
  RenderMesh mesh;
  mesh.vertices = {{-5000.f, -5000.f, 500.f}, {5000.f, -5000.f, 500.f}, {5000.f, 5000.f, 500.f},
                   {-5000.f, 5000.f, 500.f},  {-10.f, -10.f, 200.f},    {10.f, -10.f, 200.f},
                   {0.f, 10.f, 200.f}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
  mesh.surface.assign(3, Surface::kFace);
  const RayCaster caster(mesh, Eigen::Vector3d::Zero());
  const auto front = caster.cast(Eigen::Vector3d(0.0, 0.0, 1.0));
  ASSERT_TRUE(front);
  EXPECT_EQ(front->triangle, 2u);
  EXPECT_NEAR(front->distance, 200.0, 1e-9);
  const auto wall = caster.cast(Eigen::Vector3d(0.5, 0.3, 1.0));
  ASSERT_TRUE(wall);
  EXPECT_NEAR(wall->point.z(), 500.0, 1e-9);
}

// Each triangle split in three at its centroid: the same surface with three
// times the triangles (a face of ~17,000 becomes ~50,000).
RenderMesh split_at_centroids(const RenderMesh& mesh) {
  RenderMesh out;
  out.vertices = mesh.vertices;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& [a, b, c] = mesh.triangles[t];
    const auto m = static_cast<std::uint32_t>(out.vertices.size());
    out.vertices.push_back((mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) / 3.0f);
    out.triangles.push_back({a, b, m});
    out.triangles.push_back({b, c, m});
    out.triangles.push_back({c, a, m});
    out.surface.insert(out.surface.end(), 3, mesh.surface[t]);
  }
  return out;
}

// Large meshes (a face and the face with every triangle split in three):
// the grid still finds what brute force finds, and a fan of rays over the
// face hits it. (The simulator's speed: bench/capture_bench.cpp, BM_SimulateFrame.)
TEST(RayCaster, BuildsAndCastsOnLargeMeshes) {
  const RenderMesh face = face_mesh(1'000'002);
  const RenderMesh fine = split_at_centroids(face);
  expect_matches_brute_force(fine, Eigen::Vector3d(25.0, 0.0, 0.0), 8, 500);
  for (const RenderMesh* mesh : {&face, &fine}) {
    const RayCaster caster(*mesh, Eigen::Vector3d(25.0, 0.0, 0.0));
    ProtocolRng rng(7);
    int hits = 0;
    for (int i = 0; i < 5000; ++i) {
      const auto hit = caster.cast(Eigen::Vector3d(rng.uniform(-0.45, 0.35), rng.uniform(-0.4, 0.4), 1.0));
      hits += hit ? 1 : 0;
    }
    std::printf("[ RayCaster ] %zu triangles: %d of 5000 rays hit\n", mesh->triangles.size(), hits);
    EXPECT_GT(hits, 1000);
  }
}

}  // namespace
}  // namespace sparseface
