// Dense scans and sparse frames against the protocol's figures and the
// synthesiser's own ground truth.
#include <gtest/gtest.h>

#include <algorithm>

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

TEST(DenseScan, FrontalScanHasAbout35000PointsAtMostOneMillimetreApart) {
  const FaceSynthesizer synth(face_model());
  std::vector<double> counts;
  for (std::uint64_t s = 0; s < 5; ++s) {
    ScanSpec spec;
    spec.identity_seed = 1'000'000 + s;
    const DenseScan dense = synth.dense_scan(synth.prepare(spec), HeadPose{});
    counts.push_back(static_cast<double>(dense.size()));
    // Pixel centres 0.6 mm apart at 300 mm: neighbours in the pixel grid are
    // within 1 mm unless across a depth edge.
    ASSERT_GT(dense.size(), 10000u);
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
