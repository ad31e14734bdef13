// The map fill on real protocol frames: it covers the face the dense scan
// shows, and does not spill past it.
#include <gtest/gtest.h>

#include "geometry/coordinate_map.h"
#include "geometry/frame_points.h"
#include "synth/registration_sets.h"
#include "test_model.h"

namespace sparseface {
namespace {

TEST(MapFillOnProtocolFrames, CoversTheFaceAndStaysInsideIt) {
  const FaceSynthesizer synth(testing::face_model());
  double inside = 0, covered = 0, spilled = 0;
  for (std::uint64_t s = 0; s < 10; ++s) {
    const std::uint64_t identity = kValidationFirstIdentity + s;
    const auto seq = make_protocol_sequence(synth, identity);
    ASSERT_TRUE(seq.ok());
    const auto points = frame_points(seq->frames[0]);
    // Ground truth of where the face is: the dense scan at the same pose.
    const DenseScan dense = synth.dense_scan(synth.prepare(registration_scan_spec(synth, identity)), HeadPose{});
    MapGeometry g;
    g.center = PointCloud{points}.centroid().cast<float>();
    const DepthMap sparse_map = make_depth_map(points, g);
    const DepthMap dense_map = make_depth_map(dense.points, g);
    for (std::size_t p = 0; p < sparse_map.mask.size(); ++p) {
      if (dense_map.mask[p]) {
        ++inside;
        covered += sparse_map.mask[p];
      } else {
        spilled += sparse_map.mask[p];
      }
    }
  }
  EXPECT_GT(covered / inside, 0.95);
  EXPECT_LT(spilled / inside, 0.003);
}

}  // namespace
}  // namespace sparseface
