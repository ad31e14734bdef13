// The map fill on real protocol frames: it covers the face the dense scan
// shows, and does not spill past it.
#include <gtest/gtest.h>

#include <cstdio>

#include "geometry/coordinate_map.h"
#include "geometry/frame_points.h"
#include "synth/registration_sets.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

TEST(MapFillOnProtocolFrames, CoversTheFaceAndStaysInsideIt) {
  const FaceSynthesizer synth(testing::face_model());
  double inside = 0, covered = 0, spilled = 0;
  for (std::uint64_t s = 0; s < 20; ++s) {
    const std::uint64_t identity = kValidationFirstIdentity + s;
    const auto seq = make_protocol_sequence(synth, identity);
    ASSERT_TRUE(seq.ok());
    const auto points = frame_points(seq->frames[0]);
    // Ground truth of where the face is: the dense scan at the same pose.
    const DenseScan dense = synth.dense_scan(synth.prepare(registration_scan_spec(synth, identity)), HeadPose{});
    MapGeometry g;
    g.center = PointCloud{points}.centroid().cast<float>();
    const DepthMap sparse_map = make_depth_map(points, g);
    // Dense points are 0.6 mm apart, pixels 0.78 mm: every face pixel gets
    // one, so the unfilled dense map is the face's exact footprint.
    FillOptions no_fill;
    no_fill.fill = false;
    const DepthMap dense_map = make_depth_map(dense.points, g, no_fill);
    for (std::size_t p = 0; p < sparse_map.mask.size(); ++p) {
      if (dense_map.mask[p]) {
        ++inside;
        covered += sparse_map.mask[p];
      } else {
        spilled += sparse_map.mask[p];
      }
    }
  }
  std::printf("[ measured ] fill on 20 protocol frames: %.2f%% of the face covered, %.2f%% of its area spilled\n",
              100.0 * covered / inside, 100.0 * spilled / inside);
  // The spill is a thin ring outside the outline, about half the cell an
  // outline sample stands for (the figures: bench/README.md, "Map fill").
  EXPECT_GT(covered / inside, 0.99);
  EXPECT_LT(spilled / inside, 0.10);
}

}  // namespace
}  // namespace sparseface
