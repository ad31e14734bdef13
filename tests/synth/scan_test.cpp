// Dense scans and sparse frames against the protocol's figures and the
// synthesiser's own ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include "geometry/kdtree.h"
#include "synth/registration_sets.h"
#include "synth/synthesizer.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

using testing::face_model;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// The spacing the name promises, measured: each point against its right
// and lower neighbours in the pixel grid (pixel_i, pixel_j), across the line
// of sight (x, y: the spacing of the samples over the face; along z a
// slanted cheek adds its slope). Pixel centres are about 0.6 mm apart at
// 300 mm and grow with depth, so neighbours on the same surface (|dz| < 1
// mm) are at most 1 mm apart; neighbours across a depth step (the nose's
// side, the silhouette) may be farther. Bounds: the promised 1 mm off
// steps, the shares beyond at about twice the measured on validation
// identities 100,000..100,004 (bench/README.md, "Margins of the tests").
TEST(DenseScan, FrontalScanHasAbout35000PointsAtMostOneMillimetreApart) {
  const FaceSynthesizer synth(face_model());
  std::vector<double> counts;
  for (std::uint64_t s = 0; s < 5; ++s) {
    ScanSpec spec;
    spec.identity_seed = kValidationFirstIdentity + s;
    const DenseScan dense = synth.dense_scan(synth.prepare(spec), HeadPose{});
    counts.push_back(static_cast<double>(dense.size()));
    ASSERT_GT(dense.size(), 10000u);
    ASSERT_EQ(dense.pixel_i.size(), dense.size());
    ASSERT_EQ(dense.pixel_j.size(), dense.size());
    std::map<std::pair<std::int32_t, std::int32_t>, std::size_t> at;
    for (std::size_t k = 0; k < dense.size(); ++k) {
      EXPECT_TRUE(at.emplace(std::pair{dense.pixel_i[k], dense.pixel_j[k]}, k).second) << "two points in one pixel";
    }
    std::vector<double> spacing;
    std::size_t same_surface = 0, within = 0;
    double same_surface_max = 0.0;
    for (std::size_t k = 0; k < dense.size(); ++k) {
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        const auto n = at.find({dense.pixel_i[k] + di, dense.pixel_j[k] + dj});
        if (n == at.end()) continue;
        const Eigen::Vector3f d = dense.points[k] - dense.points[n->second];
        const double lateral = d.head<2>().norm();
        spacing.push_back(lateral);
        within += lateral <= 1.0;
        if (std::abs(d.z()) < 1.0f) {
          ++same_surface;
          same_surface_max = std::max(same_surface_max, lateral);
        }
      }
    }
    ASSERT_GT(spacing.size(), dense.size());  // nearly two neighbours a point
    const double n = static_cast<double>(spacing.size());
    const double m = median(spacing);
    std::printf(
        "[ scan     ] identity %llu: %zu points; grid neighbours: median %.3f mm apart, %.2f%% within 1 mm; "
        "on one surface %.1f%% of them, at most %.3f mm apart\n",
        static_cast<unsigned long long>(spec.identity_seed), dense.size(), m, 100.0 * static_cast<double>(within) / n,
        100.0 * static_cast<double>(same_surface) / n, same_surface_max);
    EXPECT_LE(same_surface_max, 1.0) << spec.identity_seed;
    EXPECT_GT(static_cast<double>(same_surface) / n, 0.78) << spec.identity_seed;
    EXPECT_GT(static_cast<double>(within) / n, 0.965) << spec.identity_seed;
    EXPECT_GT(m, 0.6) << spec.identity_seed;
    EXPECT_LT(m, 0.8) << spec.identity_seed;
  }
  const double m = median(counts);
  EXPECT_GT(m, 30000);
  EXPECT_LT(m, 40000);
}

TEST(SparseFrame, FrontalFramesHaveAbout1000Points) {
  const FaceSynthesizer synth(face_model());
  std::vector<double> counts;
  for (std::uint64_t s = 0; s < 20; ++s) {
    const auto seq = make_protocol_sequence(synth, 1'000'000 + s);
    ASSERT_TRUE(seq.ok()) << seq.error().message;
    counts.push_back(seq->frames[0].count);
    EXPECT_EQ(check(seq->frames[0]), FrameCheck::kOk);
  }
  const double m = median(counts);
  EXPECT_GE(m, 900);
  EXPECT_LE(m, 1100);
}

}  // namespace
}  // namespace sparseface
