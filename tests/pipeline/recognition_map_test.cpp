// The recognition depth map's values against surfaces of known depth.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/recognition_map.h"

namespace sparseface {
namespace {

std::vector<Eigen::Vector3f> plane(float z, float half_mm, float step_mm) {
  std::vector<Eigen::Vector3f> out;
  for (float x = -half_mm; x <= half_mm; x += step_mm) {
    for (float y = -half_mm; y <= half_mm; y += step_mm) out.emplace_back(x, y, z);
  }
  return out;
}

TEST(RecognitionMap, HeightTowardsTheSensor) {
  auto m = RecognitionMapper::create();
  ASSERT_TRUE(m.ok());
  std::vector<float> out(m->plane_size());
  // 20 mm behind the canonical nose tip: h = (100 - 20) / 100 everywhere covered.
  auto measured = m->render(plane(320.0f, 40.0f, 1.0f), RigidTransform::identity(), out);
  ASSERT_TRUE(measured.ok());
  EXPECT_GT(*measured, 400u);
  const int s = m->options().size;
  EXPECT_NEAR(out[static_cast<std::size_t>(s / 2) * s + s / 2], 0.8f, 1e-5f);
  // Far outside the plane: no data reads 0.
  EXPECT_EQ(out[0], 0.0f);
}

TEST(RecognitionMap, AveragesThePointsOfAPixelAndAppliesTheTransform) {
  RecognitionMapOptions o;
  o.fill.fill = false;
  auto m = RecognitionMapper::create(o);
  ASSERT_TRUE(m.ok());
  std::vector<float> out(m->plane_size());
  // Two points in the pixel right of centre at depths 10 and 30 mm: mean 20.
  const std::vector<Eigen::Vector3f> pts{{0.5f, 0.5f, 310.0f}, {0.6f, 0.4f, 330.0f}};
  ASSERT_TRUE(m->render(pts, RigidTransform::identity(), out).ok());
  const int s = o.size;
  const std::size_t centre = static_cast<std::size_t>(s / 2) * s + s / 2;
  EXPECT_NEAR(out[centre], 0.8f, 1e-5f);
  // Moved 50 mm away from the sensor by the alignment: depth 70 mm, h 0.3.
  RigidTransform away;
  away.translation = {0.0, 0.0, 50.0};
  ASSERT_TRUE(m->render(pts, away, out).ok());
  EXPECT_NEAR(out[centre], 0.3f, 1e-5f);
}

TEST(RecognitionMap, RefusesBadOptionsAndSizes) {
  RecognitionMapOptions o;
  o.size = 4;
  EXPECT_FALSE(RecognitionMapper::create(o).ok());
  o.size = 64;
  o.extent_mm = 0.0f;
  EXPECT_FALSE(RecognitionMapper::create(o).ok());
  auto m = RecognitionMapper::create();
  ASSERT_TRUE(m.ok());
  std::vector<float> small(10);
  EXPECT_FALSE(m->render(plane(300.0f, 5.0f, 1.0f), RigidTransform::identity(), small).ok());
}

}  // namespace
}  // namespace sparseface
