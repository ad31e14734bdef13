// The quality score against ground truth: high at the true transform, low a
// few degrees or millimetres away from it.
#include <gtest/gtest.h>

#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "pipeline/registration_quality.h"
#include "synth/registration_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

RigidTransform truth_in_camera(const PairRecord& p) {
  return RigidTransform::about_pivot(p.truth.rotation, p.centroid, p.truth.translation);
}

TEST(RegistrationQuality, TrueTransformScoresHighAndWrongOnesLow) {
  const FaceSynthesizer synth(face_model());
  for (auto set : {RegistrationSet::kStandard, RegistrationSet::kDifficult}) {
    for (std::uint64_t identity = 150020; identity < 150024; ++identity) {
      const auto pair = make_registration_pair(synth, set, identity);
      ASSERT_TRUE(pair.ok());
      IcpTarget target;
      ASSERT_TRUE(target.prepare(pair->target).ok());
      const auto source = frame_points(pair->source);
      const RigidTransform truth = truth_in_camera(*pair);
      const RegistrationQuality good = assess_registration(target, source, truth);
      const RigidTransform turned = RigidTransform::about_pivot(Quaternion::from_euler({0.0, 0.0, 5.0}), pair->centroid,
                                                                Eigen::Vector3d::Zero()) *
                                    truth;
      const RigidTransform shifted = RigidTransform{Quaternion{}, Eigen::Vector3d(0.0, 0.0, 4.0)} * truth;
      const RegistrationQuality bad_r = assess_registration(target, source, turned);
      const RegistrationQuality bad_t = assess_registration(target, source, shifted);
      // The true transform scores well above the wrong ones (the scores on
      // these pairs: bench/README.md, "Margins of the tests").
      EXPECT_GT(good.score, 0.6);
      EXPECT_TRUE(good.trusted);
      EXPECT_LT(bad_r.score, good.score - 0.15);
      EXPECT_LT(bad_t.score, good.score - 0.3);
      EXPECT_FALSE(bad_t.trusted);
    }
  }
}

TEST(RegistrationQuality, UnpreparedTargetOrEmptySourceIsUntrusted) {
  IcpTarget target;
  const std::vector<Eigen::Vector3f> source = {{0, 0, 300}};
  EXPECT_FALSE(assess_registration(target, source, RigidTransform{}).trusted);
  EXPECT_EQ(assess_registration(target, {}, RigidTransform{}).score, 0.0);
}

}  // namespace
}  // namespace sparseface
