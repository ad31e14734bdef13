// Coordinate and depth maps against surfaces whose truth is known: planes and
// a sphere, sampled densely (one point per pixel) and sparsely (a jittered
// 3.75 mm lattice, the sensor's spacing on a face).
#include "geometry/coordinate_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace sparseface {
namespace {

constexpr float kSpacing = 3.75f;  // mm between samples, as on a face at 300 mm
constexpr float kJitter = 0.75f;   // +- mm on x and y, a fifth of the spacing

// The map's centre on purpose not on a pixel corner or at the origin.
MapGeometry test_geometry() {
  MapGeometry g;
  g.center = {2.3f, -1.7f, 300.0f};
  return g;
}

using Surface = std::function<float(float x, float y)>;  // z of the surface at camera (x, y)

// z = 300 + 0.2 x - 0.15 y: a face turned and tilted by about 10 degrees.
float plane_z(float x, float y) { return 300.0f + 0.2f * x - 0.15f * y; }

// The front cap of a sphere of radius 80 mm whose front point is at z = 300.
constexpr float kSphereRadius = 80.0f;
const Eigen::Vector3f kSphereCenter{0.0f, 0.0f, 380.0f};
float sphere_z(float x, float y) {
  const float r2 =
      (x - kSphereCenter.x()) * (x - kSphereCenter.x()) + (y - kSphereCenter.y()) * (y - kSphereCenter.y());
  return kSphereCenter.z() - std::sqrt(kSphereRadius * kSphereRadius - r2);
}

// Jittered lattice samples of `surface` inside the disk of `radius` around
// (cx, cy); `keep` may cut holes.
std::vector<Eigen::Vector3f> sample_disk(const Surface& surface, float cx, float cy, float radius, std::uint32_t seed,
                                         const std::function<bool(float, float)>& keep = nullptr) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-kJitter, kJitter);
  std::vector<Eigen::Vector3f> points;
  const int n = static_cast<int>(std::ceil(radius / kSpacing)) + 1;
  for (int j = -n; j <= n; ++j) {
    for (int i = -n; i <= n; ++i) {
      const float x = cx + static_cast<float>(i) * kSpacing + jitter(rng);
      const float y = cy + static_cast<float>(j) * kSpacing + jitter(rng);
      if (std::hypot(x - cx, y - cy) > radius) continue;
      if (keep && !keep(x, y)) continue;
      points.emplace_back(x, y, surface(x, y));
    }
  }
  return points;
}

// Where each measured pixel's point came from: the values must be exactly
// point - center, computed in the same float arithmetic.
void expect_measured_pixels_hold_their_points(const CoordinateMap& map, const std::vector<Eigen::Vector3f>& points,
                                              const MapGeometry& g) {
  int checked = 0;
  for (const Eigen::Vector3f& p : points) {
    const std::optional<Pixel> pixel = project_to_pixel(p, g);
    if (!pixel) continue;
    const std::size_t i = map.index(pixel->row, pixel->col);
    ASSERT_EQ(map.measured[i], 1);
    ASSERT_EQ(map.mask[i], 1);
    // With at most one point per pixel (true for these samplings), it is this one.
    EXPECT_EQ(map.x[i], p.x() - g.center.x());
    EXPECT_EQ(map.y[i], p.y() - g.center.y());
    EXPECT_EQ(map.z[i], p.z() - g.center.z());
    ++checked;
  }
  EXPECT_EQ(checked, std::count(map.measured.begin(), map.measured.end(), 1));
}

struct FillStats {
  int interior = 0, interior_valid = 0;  // pixels whose centre is well inside the sampled disk
  int valid_far_outside = 0;             // valid pixels farther than 2 spacings outside it
  float max_surface_error = 0.0f;        // filled point (x, y, z) vs the surface at its own (x, y)
  float max_center_depth_error = 0.0f;   // filled z vs the surface at the pixel centre, interior only
  float max_center_offset = 0.0f;        // filled (x, y) vs the pixel centre, anywhere
  float max_interior_offset = 0.0f;      // the same, interior only
};

FillStats fill_stats(const CoordinateMap& map, const MapGeometry& g, const Surface& surface, float cx, float cy,
                     float radius, float interior_radius) {
  FillStats s;
  for (int row = 0; row < map.height; ++row) {
    for (int col = 0; col < map.width; ++col) {
      const std::size_t i = map.index(row, col);
      const Eigen::Vector2f c = pixel_center({row, col}, g);
      const float r = std::hypot(c.x() - cx, c.y() - cy);
      if (r < interior_radius) {
        ++s.interior;
        s.interior_valid += map.mask[i];
      }
      if (map.mask[i] != 0 && r > radius + 2.0f * kSpacing) ++s.valid_far_outside;
      if (map.mask[i] == 0 || map.measured[i] != 0) continue;
      const float x = map.x[i] + g.center.x(), y = map.y[i] + g.center.y(), z = map.z[i] + g.center.z();
      s.max_surface_error = std::max(s.max_surface_error, std::abs(z - surface(x, y)));
      s.max_center_offset = std::max(s.max_center_offset, std::hypot(x - c.x(), y - c.y()));
      if (r < interior_radius) {
        s.max_center_depth_error = std::max(s.max_center_depth_error, std::abs(z - surface(c.x(), c.y())));
        s.max_interior_offset = std::max(s.max_interior_offset, std::hypot(x - c.x(), y - c.y()));
      }
    }
  }
  return s;
}

void print_stats(const char* name, const FillStats& s) {
  std::printf(
      "[ measured ] %s: interior valid %d/%d (%.2f%%), valid > 2 spacings outside %d, "
      "max |z - surface(x, y)| (all filled) %.4f mm, max |z - surface(pixel centre)| (interior) %.4f mm, "
      "filled (x, y) offset from pixel centre max %.3f mm (interior %.3f mm)\n",
      name, s.interior_valid, s.interior, 100.0 * s.interior_valid / std::max(s.interior, 1), s.valid_far_outside,
      static_cast<double>(s.max_surface_error), static_cast<double>(s.max_center_depth_error),
      static_cast<double>(s.max_center_offset), static_cast<double>(s.max_interior_offset));
}

TEST(MapGeometry, ProjectionFollowsTheFormula) {
  MapGeometry g;
  g.center = {10.0f, 20.0f, 300.0f};
  // The centre sits on the corner between the four middle pixels.
  EXPECT_EQ(project_to_pixel({10.0f, 20.0f, 0.0f}, g)->col, 128);
  EXPECT_EQ(project_to_pixel({10.0f, 20.0f, 0.0f}, g)->row, 128);
  EXPECT_EQ(project_to_pixel({9.9f, 19.9f, 0.0f}, g)->col, 127);
  EXPECT_EQ(project_to_pixel({9.9f, 19.9f, 0.0f}, g)->row, 127);
  // +y is down the rows, +x along the columns.
  const Pixel p = *project_to_pixel({10.0f + 3.5f * 0.78125f, 20.0f - 10.5f * 0.78125f, 0.0f}, g);
  EXPECT_EQ(p.col, 131);
  EXPECT_EQ(p.row, 117);
  // 100 mm either side: the first pixel in, the last pixel out.
  EXPECT_EQ(project_to_pixel({-90.0f, 20.0f, 0.0f}, g)->col, 0);
  EXPECT_FALSE(project_to_pixel({-90.01f, 20.0f, 0.0f}, g).has_value());
  EXPECT_FALSE(project_to_pixel({110.0f, 20.0f, 0.0f}, g).has_value());
  EXPECT_FALSE(project_to_pixel({std::numeric_limits<float>::quiet_NaN(), 20.0f, 0.0f}, g).has_value());
  EXPECT_FALSE(project_to_pixel({1e30f, 20.0f, 0.0f}, g).has_value());
  // The inverse for pixel centres.
  for (const Pixel q : {Pixel{0, 0}, Pixel{128, 128}, Pixel{17, 250}, Pixel{255, 255}}) {
    const Eigen::Vector2f c = pixel_center(q, g);
    const Pixel back = *project_to_pixel({c.x(), c.y(), 0.0f}, g);
    EXPECT_EQ(back.row, q.row);
    EXPECT_EQ(back.col, q.col);
  }
}

TEST(CoordinateMap, DensePlaneEveryPixelHoldsExactlyItsPoint) {
  const MapGeometry g = test_geometry();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> inside(0.1f, 0.9f);  // away from pixel borders
  std::vector<Eigen::Vector3f> points;
  for (int row = 0; row < g.height; ++row) {
    for (int col = 0; col < g.width; ++col) {
      const float x = g.center.x() + (static_cast<float>(col) + inside(rng) - 128.0f) * g.pixel_mm;
      const float y = g.center.y() + (static_cast<float>(row) + inside(rng) - 128.0f) * g.pixel_mm;
      points.emplace_back(x, y, plane_z(x, y));
    }
  }
  for (const bool fill : {true, false}) {
    FillOptions options;
    options.fill = fill;
    const CoordinateMap map = make_coordinate_map(points, g, options);
    ASSERT_EQ(map.width, 256);
    ASSERT_EQ(map.height, 256);
    ASSERT_EQ(map.x.size(), 256u * 256u);
    EXPECT_EQ(std::count(map.measured.begin(), map.measured.end(), 1), 256 * 256);
    expect_measured_pixels_hold_their_points(map, points, g);
  }
}

TEST(CoordinateMap, SparsePlaneFillLiesOnThePlaneAndCoversTheDisk) {
  const MapGeometry g = test_geometry();
  const float radius = 70.0f;
  const std::vector<Eigen::Vector3f> points = sample_disk(plane_z, 0.0f, 0.0f, radius, 11);
  const CoordinateMap map = make_coordinate_map(points, g);
  expect_measured_pixels_hold_their_points(map, points, g);

  const FillStats s = fill_stats(map, g, plane_z, 0.0f, 0.0f, radius, radius - kSpacing);
  print_stats("plane", s);
  EXPECT_GT(s.interior_valid, 0.98 * s.interior);
  EXPECT_EQ(s.valid_far_outside, 0);
  // A filled value is a convex combination of points on the plane, so it is on
  // the plane up to float rounding (values ~100 mm, float eps 1.2e-7).
  EXPECT_LT(s.max_surface_error, 1e-3f);
  // The filled (x, y) is the weighted centroid of the samples, off the pixel
  // centre by the jitter (+-0.75 mm) and the pixel quantisation of the weights
  // (+-0.39 mm) averaged over about 8 samples: 1 mm allowed where the kernel
  // (radius 3 sigma, 2.4 spacings) lies inside the disk, 3 spacings in.
  // Nearer the outline the centroid leans inward, to the side that holds the
  // samples: 1.5 mm allowed one spacing inside it (the worst offsets over ten
  // seeds: bench/README.md, "Margins of the tests"). Read at the pixel centre, as a
  // depth map is, the error is the slope (0.25) times that offset.
  EXPECT_LT(s.max_interior_offset, 1.5f);
  EXPECT_LT(s.max_center_depth_error, 0.25f * 1.5f);
  const FillStats deep = fill_stats(map, g, plane_z, 0.0f, 0.0f, radius, radius - 3.0f * kSpacing);
  print_stats("plane, 3 spacings inside", deep);
  EXPECT_LT(deep.max_interior_offset, 1.0f);
  EXPECT_LT(deep.max_center_depth_error, 0.25f * 1.0f);
}

// Distance of the filled points within `within` mm of the axis to the sphere.
float max_radial_error(const CoordinateMap& map, const MapGeometry& g, float within) {
  float worst = 0.0f;
  for (std::size_t i = 0; i < map.mask.size(); ++i) {
    if (map.mask[i] == 0 || map.measured[i] != 0) continue;
    const Eigen::Vector3f p = Eigen::Vector3f(map.x[i], map.y[i], map.z[i]) + g.center;
    if (std::hypot(p.x(), p.y()) > within) continue;
    worst = std::max(worst, std::abs((p - kSphereCenter).norm() - kSphereRadius));
  }
  return worst;
}

TEST(CoordinateMap, SparseSphereFillIsCloseToTheSphere) {
  const MapGeometry g = test_geometry();
  const float radius = 75.0f;  // sampled out to 20 degrees from grazing
  const std::vector<Eigen::Vector3f> points = sample_disk(sphere_z, 0.0f, 0.0f, radius, 12);
  const CoordinateMap map = make_coordinate_map(points, g);
  expect_measured_pixels_hold_their_points(map, points, g);

  // Interior: within 60 mm of the axis, where the surface slopes by up to
  // 1.13 (48 degrees), steeper than most of a face.
  const FillStats s = fill_stats(map, g, sphere_z, 0.0f, 0.0f, radius, 60.0f);
  print_stats("sphere r<60", s);
  EXPECT_GT(s.interior_valid, 0.98 * s.interior);
  EXPECT_EQ(s.valid_far_outside, 0);

  // An average of points on a sphere lies inside it by about
  // spread^2 / (2 R): (2 sigma^2 + jitter^2) / 160 mm ~ 0.12 mm facing the
  // camera, more where it slopes and the samples spread wider along the
  // surface than across the map (by 1 / cos, 1.5 at 60 mm); 0.3 mm allowed
  // (the worst over ten seeds: bench/README.md, "Margins of the tests").
  const float radial = max_radial_error(map, g, 60.0f);
  std::printf("[ measured ] sphere r<60: max | |p - c| - R | of filled points %.4f mm\n", static_cast<double>(radial));
  EXPECT_LT(radial, 0.3f);

  // Read at the pixel centre: slope times the centroid offset (< 1 mm this
  // far, 4 spacings, inside the outline, as on the plane) plus that shortfall
  // inside the curve (< 0.3 mm), so < 1.13 * 1 + 0.3 mm within 60 mm of the
  // axis and < 0.6 * 1 + 0.3 mm within 40 mm (the worst over ten seeds:
  // bench/README.md, "Margins of the tests").
  EXPECT_LT(s.max_interior_offset, 1.0f);
  EXPECT_LT(s.max_center_depth_error, 1.13f * 1.0f + 0.3f);
  const FillStats inner = fill_stats(map, g, sphere_z, 0.0f, 0.0f, radius, 40.0f);
  print_stats("sphere r<40", inner);
  EXPECT_LT(inner.max_center_depth_error, 0.6f * 1.0f + 0.3f);
}

// Holes cut out of the lattice by node: the node (i, j) sits at
// (i, j) * kSpacing and its sample within the jitter (< half a spacing) of it.
// These lie inside a disk of radius 60 mm around the origin, more than a
// kernel radius (9.4 mm) apart, each given by its lowest node and its width in
// samples; `centre` is the middle of the missing block.
struct LatticeHole {
  int i0, j0, width;
  bool cuts(float x, float y) const {
    const int i = static_cast<int>(std::lround(x / kSpacing)), j = static_cast<int>(std::lround(y / kSpacing));
    return i >= i0 && i < i0 + width && j >= j0 && j < j0 + width;
  }
  Eigen::Vector2f centre() const {
    const float half = 0.5f * static_cast<float>(width - 1);
    return {(static_cast<float>(i0) + half) * kSpacing, (static_cast<float>(j0) + half) * kSpacing};
  }
};
constexpr LatticeHole kDropout{4, 4, 1};      // one sample, at (15, 15)
constexpr LatticeHole kPairHole{-6, 3, 2};    // 2 x 2 samples, centred at (-20.6, 13.1)
constexpr LatticeHole kTripleHole{7, -5, 3};  // 3 x 3 samples, centred at (30, -15)

bool outside_lattice_holes(float x, float y) {
  return !kDropout.cuts(x, y) && !kPairHole.cuts(x, y) && !kTripleHole.cuts(x, y);
}

// The support (weight / full weight) at the default threshold, on jittered
// lattices: its range inside the face, at the centre of holes of 1, 2 and 3
// missing samples across, and past the outline (the ranges over 40 seeds and
// on the exact lattice: bench/README.md, "Margins of the tests").
TEST(CoordinateMap, SupportMarginsOfTheDefaultThreshold) {
  const MapGeometry g = test_geometry();
  const FillOptions options;
  const float full = (g.pixel_mm / options.sample_spacing_mm) * (g.pixel_mm / options.sample_spacing_mm);
  float interior_min = 1e9f, interior_max = 0.0f, outside_max = 0.0f;
  float dropout = 1e9f, pair_hole = 1e9f, triple_hole = 0.0f;
  for (std::uint32_t seed = 20; seed < 25; ++seed) {
    CoordinateMap map;
    FillScratch scratch;
    make_coordinate_map(sample_disk(plane_z, 0.0f, 0.0f, 60.0f, seed), g, options, map, scratch);
    for (int row = 0; row < map.height; ++row) {
      for (int col = 0; col < map.width; ++col) {
        const Eigen::Vector2f c = pixel_center({row, col}, g);
        const float support = scratch.weight[map.index(row, col)] / full;
        const float r = std::hypot(c.x(), c.y());
        if (r < 55.0f) {
          interior_min = std::min(interior_min, support);
          interior_max = std::max(interior_max, support);
        }
        if (r > 60.0f + 1.5f * kSpacing) outside_max = std::max(outside_max, support);
      }
    }

    make_coordinate_map(sample_disk(plane_z, 0.0f, 0.0f, 60.0f, seed, outside_lattice_holes), g, options, map, scratch);
    const auto support_at = [&](const LatticeHole& hole) {
      const Pixel p = *project_to_pixel({hole.centre().x(), hole.centre().y(), 0.0f}, g);
      return scratch.weight[map.index(p.row, p.col)] / full;
    };
    dropout = std::min(dropout, support_at(kDropout));
    pair_hole = std::min(pair_hole, support_at(kPairHole));
    triple_hole = std::max(triple_hole, support_at(kTripleHole));
  }
  std::printf(
      "[ measured ] support: interior %.3f..%.3f, at the centre of a hole of 1 sample >= %.3f, "
      "2 x 2 >= %.3f, 3 x 3 <= %.3f, beyond 1.5 spacings outside <= %.3f (threshold %.2f)\n",
      static_cast<double>(interior_min), static_cast<double>(interior_max), static_cast<double>(dropout),
      static_cast<double>(pair_hole), static_cast<double>(triple_hole), static_cast<double>(outside_max),
      static_cast<double>(options.min_support));
  // The face's interior is far above the threshold, so the sparser patches of
  // a real frame (one point at random per cell) still fill.
  EXPECT_GT(interior_min, 2.0f * options.min_support);
  // A one-sample hole is bridged, three across are not; two across sit at
  // the threshold, bridged or not by chance.
  EXPECT_GT(dropout, options.min_support);
  EXPECT_GT(pair_hole, 0.5f * options.min_support);
  EXPECT_LT(triple_hole, options.min_support);
  // The fill stops within 1.5 spacings of the outline.
  EXPECT_LT(outside_max, options.min_support);
}

TEST(CoordinateMap, SmallHolesAreFilledOnTheSurfaceButBigHolesAreNot) {
  const MapGeometry g = test_geometry();
  // The lattice holes above, and nothing within 10 mm of (-30, -20).
  const auto keep = [](float x, float y) {
    return outside_lattice_holes(x, y) && std::hypot(x + 30.0f, y + 20.0f) > 10.0f;
  };
  const std::vector<Eigen::Vector3f> points = sample_disk(plane_z, 0.0f, 0.0f, 70.0f, 13, keep);
  const CoordinateMap map = make_coordinate_map(points, g);
  const auto pixel_at = [&](const Eigen::Vector2f& xy) { return *project_to_pixel({xy.x(), xy.y(), 0.0f}, g); };
  const auto valid_at = [&](const Eigen::Vector2f& xy) {
    const Pixel p = pixel_at(xy);
    return map.mask[map.index(p.row, p.col)] != 0;
  };

  // A missing sample is filled, with points on the plane
  // (a convex combination of its points) near the pixel centre (< 1 mm, as
  // inside the face), so a depth read there is off by the slope (0.25) times
  // that at most.
  for (const LatticeHole& hole : {kDropout}) {
    ASSERT_TRUE(valid_at(hole.centre())) << hole.width;
    const Pixel p = pixel_at(hole.centre());
    const std::size_t i = map.index(p.row, p.col);
    ASSERT_EQ(map.measured[i], 0);
    const Eigen::Vector2f c = pixel_center(p, g);
    const float x = map.x[i] + g.center.x(), y = map.y[i] + g.center.y(), z = map.z[i] + g.center.z();
    EXPECT_LT(std::abs(z - plane_z(x, y)), 1e-3f) << hole.width;
    EXPECT_LT(std::hypot(x - c.x(), y - c.y()), 1.0f) << hole.width;
    EXPECT_LT(std::abs(z - plane_z(c.x(), c.y())), 0.25f * 1.0f) << hole.width;
  }
  // Three missing samples across (15 mm between the samples around it) keep
  // an unfilled core around the centre.
  EXPECT_FALSE(valid_at(kTripleHole.centre()));
  // A 20 mm hole fills in from its rim, as the fill passes the outline; no
  // pixel within 4 mm of its centre fills (the cores' measured radii:
  // bench/README.md, "Margins of the tests").
  int core = 0;
  for (int row = 0; row < map.height; ++row) {
    for (int col = 0; col < map.width; ++col) {
      const Eigen::Vector2f c = pixel_center({row, col}, g);
      if (std::hypot(c.x() + 30.0f, c.y() + 20.0f) >= 4.0f) continue;
      ++core;
      EXPECT_EQ(map.mask[map.index(row, col)], 0) << row << " " << col;
    }
  }
  EXPECT_GT(core, 60);  // pi (4 / 0.78)^2 = 82 pixels
}

TEST(CoordinateMap, NearestPointWinsACollision) {
  const MapGeometry g = test_geometry();
  const Eigen::Vector3f far{1.0f, 1.0f, 320.0f}, near{1.1f, 1.05f, 310.0f}, near_twin{1.2f, 1.1f, 310.0f};
  ASSERT_EQ(project_to_pixel(far, g)->col, project_to_pixel(near, g)->col);
  ASSERT_EQ(project_to_pixel(far, g)->row, project_to_pixel(near_twin, g)->row);
  const Pixel pixel = *project_to_pixel(far, g);
  for (const std::vector<Eigen::Vector3f>& points :
       {std::vector<Eigen::Vector3f>{far, near}, std::vector<Eigen::Vector3f>{near, far}}) {
    const CoordinateMap map = make_coordinate_map(points, g);
    const std::size_t i = map.index(pixel.row, pixel.col);
    EXPECT_EQ(map.x[i], near.x() - g.center.x());
    EXPECT_EQ(map.y[i], near.y() - g.center.y());
    EXPECT_EQ(map.z[i], near.z() - g.center.z());
    const DepthMap depth = make_depth_map(points, g);
    EXPECT_EQ(depth.depth[i], near.z() - g.center.z());
  }
  // A tie keeps the first.
  const std::vector<Eigen::Vector3f> tie{near_twin, near};
  const CoordinateMap map = make_coordinate_map(tie, g);
  EXPECT_EQ(map.x[map.index(pixel.row, pixel.col)], near_twin.x() - g.center.x());
}

TEST(CoordinateMap, PointsOutsideTheMapAndNonFinitePointsAreDropped) {
  const MapGeometry g = test_geometry();
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<Eigen::Vector3f> points{{500.0f, 0.0f, 300.0f}, {0.0f, -500.0f, 300.0f}, {nan, 0.0f, 300.0f},
                                            {0.0f, 0.0f, nan},      {0.0f, 0.0f, inf},       {0.0f, 0.0f, 300.0f}};
  const CoordinateMap map = make_coordinate_map(points, g);
  EXPECT_EQ(std::count(map.measured.begin(), map.measured.end(), 1), 1);
  const Pixel p = *project_to_pixel(points.back(), g);
  EXPECT_EQ(map.z[map.index(p.row, p.col)], 0.0f);
  // A lone point carries 0.25 of a full neighbourhood's weight at its own
  // pixel (1 / (2 pi sigma^2) per pixel against one sample per spacing^2):
  // below the default threshold (0.3), so a stray point spreads into nothing
  // but its own measured pixel.
  EXPECT_EQ(std::count(map.mask.begin(), map.mask.end(), 1), 1);
  // With a threshold of 0.15 it fills the disk where that Gaussian stays
  // >= 0.15, within sigma sqrt(2 ln(0.25 / 0.15)) = 1.0 sigma (3 mm):
  // exactly the 45 pixels whose centres lie within 3 mm of its pixel's.
  FillOptions lenient;
  lenient.min_support = 0.15f;
  const CoordinateMap spread = make_coordinate_map(points, g, lenient);
  const float sigma_mm = lenient.sigma_mm;
  int wrong = 0;
  for (int row = 0; row < spread.height; ++row) {
    for (int col = 0; col < spread.width; ++col) {
      const float d = std::hypot(static_cast<float>(row - p.row), static_cast<float>(col - p.col)) * g.pixel_mm;
      if ((spread.mask[spread.index(row, col)] != 0) != (d <= sigma_mm)) ++wrong;
      if (spread.mask[spread.index(row, col)] == 0) continue;
      EXPECT_EQ(spread.z[spread.index(row, col)], 0.0f);  // the average of one point is that point
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(std::count(spread.mask.begin(), spread.mask.end(), 1), 45);

  const CoordinateMap empty = make_coordinate_map({}, g);
  EXPECT_EQ(std::count(empty.mask.begin(), empty.mask.end(), 1), 0);
}

TEST(CoordinateMap, WithoutFillOnlyMeasuredPixelsAreValid) {
  const MapGeometry g = test_geometry();
  const std::vector<Eigen::Vector3f> points = sample_disk(sphere_z, 0.0f, 0.0f, 60.0f, 14);
  FillOptions options;
  options.fill = false;
  const CoordinateMap map = make_coordinate_map(points, g, options);
  EXPECT_EQ(map.mask, map.measured);
  for (std::size_t i = 0; i < map.mask.size(); ++i) {
    if (map.mask[i] == 0) {
      ASSERT_EQ(map.z[i], 0.0f);
    }
  }
}

TEST(DepthMap, EqualsTheCoordinateMapsZChannel) {
  const MapGeometry g = test_geometry();
  const std::vector<Eigen::Vector3f> points = sample_disk(sphere_z, 5.0f, -3.0f, 75.0f, 15);
  for (const bool fill : {true, false}) {
    FillOptions options;
    options.fill = fill;
    const CoordinateMap map = make_coordinate_map(points, g, options);
    const DepthMap depth = make_depth_map(points, g, options);
    EXPECT_EQ(depth.width, map.width);
    EXPECT_EQ(depth.height, map.height);
    EXPECT_EQ(depth.depth, map.z);  // bit for bit
    EXPECT_EQ(depth.mask, map.mask);
    EXPECT_EQ(depth.measured, map.measured);
  }
}

TEST(CoordinateMap, FillIsDeterministicAndReusedBuffersGiveTheSameMap) {
  const MapGeometry g = test_geometry();
  const std::vector<Eigen::Vector3f> points = sample_disk(sphere_z, 0.0f, 0.0f, 75.0f, 16);
  const CoordinateMap first = make_coordinate_map(points, g);
  const CoordinateMap second = make_coordinate_map(points, g);
  EXPECT_EQ(first.x, second.x);
  EXPECT_EQ(first.y, second.y);
  EXPECT_EQ(first.z, second.z);
  EXPECT_EQ(first.mask, second.mask);

  // A map and scratch last used for another cloud, at another size, then this one.
  CoordinateMap reused;
  FillScratch scratch;
  MapGeometry small = g;
  small.width = 64;
  small.height = 100;
  make_coordinate_map(sample_disk(plane_z, 0.0f, 0.0f, 90.0f, 17), small, {}, reused, scratch);
  make_coordinate_map(sample_disk(plane_z, 0.0f, 0.0f, 90.0f, 18), g, {}, reused, scratch);
  const float* x_storage = reused.x.data();
  make_coordinate_map(points, g, {}, reused, scratch);
  EXPECT_EQ(reused.x.data(), x_storage);  // no reallocation for a map of the same size
  EXPECT_EQ(reused.x, first.x);
  EXPECT_EQ(reused.y, first.y);
  EXPECT_EQ(reused.z, first.z);
  EXPECT_EQ(reused.mask, first.mask);
  EXPECT_EQ(reused.measured, first.measured);

  DepthMap depth;
  make_depth_map(points, small, {}, depth, scratch);
  make_depth_map(points, g, {}, depth, scratch);
  EXPECT_EQ(depth.depth, first.z);
}

TEST(CoordinateMap, FaceAtTheMapEdgeIsClippedNotWrapped) {
  // Samples run off the left edge: the fill must not wrap to the right edge.
  const MapGeometry g = test_geometry();
  const std::vector<Eigen::Vector3f> points = sample_disk(plane_z, -95.0f, 0.0f, 30.0f, 19);
  const CoordinateMap map = make_coordinate_map(points, g);
  for (int row = 0; row < map.height; ++row) {
    for (int col = map.width / 2; col < map.width; ++col) ASSERT_EQ(map.mask[map.index(row, col)], 0);
  }
  EXPECT_GT(std::count(map.mask.begin(), map.mask.end(), 1), 0);
}

}  // namespace
}  // namespace sparseface
