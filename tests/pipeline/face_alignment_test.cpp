// Canonical alignment against ground truth: a face synthesised at a known
// head pose must come back to the standard pose, where the canonical face
// (the mean face) lies, up to how much an identity differs from the mean.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/test_model.h"
#include "geometry/frame_points.h"
#include "pipeline/face_alignment.h"
#include "synth/canonical_face.h"
#include "synth/recognition_sets.h"

namespace sparseface {
namespace {

using testing::face_model;

// Identities of the validation range (PROTOCOLS.md), never test seeds.
constexpr std::uint64_t kIdentity = 150'123;

struct Case {
  double roll, pitch, yaw;
  bool sparse;
};

// Where alignment puts a head seen at a pose: the residual transform from
// the standard pose (identity for the mean face itself).
RigidTransform residual_of(const FaceSynthesizer& synth, FaceAligner& aligner, const Case& c) {
  RecognitionEntry e;
  e.identity_seed = kIdentity;
  e.base_pose = {c.roll, c.pitch, c.yaw};
  std::vector<Eigen::Vector3f> cloud;
  if (c.sparse) {
    auto seq = make_recognition_sequence(synth, e);
    EXPECT_TRUE(seq.ok());
    cloud = frame_points(seq->frames[0]);
  } else {
    cloud = make_recognition_dense_scan(synth, e).points;
  }
  auto a = aligner.align(cloud);
  EXPECT_TRUE(a.ok()) << a.error().message;
  EXPECT_TRUE(a->accepted) << "fitness " << a->fine.fitness;
  // The head pose maps the standard pose to the camera; alignment undoes it.
  return a->to_canonical * base_head_pose(e).transform();
}

// Bounds: about twice what this face measures (bench/README.md, "Margins of
// the tests"). Against the standard pose the residual holds the identity's
// own difference from the mean face; between poses it should vanish: the
// same face must land in the same canonical place however it was turned.
constexpr double kMaxRotationDeg = 2.0;
constexpr double kMaxNoseMm = 7.0;
constexpr double kMaxPoseChangeDeg = 1.8;
constexpr double kMaxPoseChangeMm = 3.5;

TEST(FaceAlignment, PutsAFaceInOneCanonicalPoseWhateverItsHeadPose) {
  const FaceSynthesizer synth(face_model());
  const std::vector<Eigen::Vector3f> canonical = canonical_face_points(synth);
  ASSERT_GT(canonical.size(), 1000u);
  auto aligner = FaceAligner::create(canonical);
  ASSERT_TRUE(aligner.ok()) << aligner.error().message;
  const Eigen::Vector3d nose(0.0, 0.0, 300.0);
  const RigidTransform frontal = residual_of(synth, *aligner, {0, 0, 0, false});
  for (const Case& c : {Case{0, 0, 30, false}, Case{8, -15, -25, false}, Case{0, 0, 0, true}, Case{0, 15, 20, true},
                        Case{-10, -10, -30, true}}) {
    const RigidTransform r = residual_of(synth, *aligner, c);
    const double angle = angle_between(r.rotation, Quaternion{}) * 180.0 / std::numbers::pi;
    const double nose_mm = (r.apply(nose) - nose).norm();
    const double change_deg = angle_between(r.rotation, frontal.rotation) * 180.0 / std::numbers::pi;
    const double change_mm = (r.apply(nose) - frontal.apply(nose)).norm();
    std::printf("pose (%.0f, %.0f, %.0f) %s: from standard %.2f deg %.2f mm, from frontal %.2f deg %.2f mm\n", c.roll,
                c.pitch, c.yaw, c.sparse ? "sparse" : "dense", angle, nose_mm, change_deg, change_mm);
    EXPECT_LT(angle, kMaxRotationDeg);
    EXPECT_LT(nose_mm, kMaxNoseMm);
    EXPECT_LT(change_deg, kMaxPoseChangeDeg);
    EXPECT_LT(change_mm, kMaxPoseChangeMm);
  }
}

TEST(FaceAlignment, RejectsWhatIsNotAFace) {
  const FaceSynthesizer synth(face_model());
  auto aligner = FaceAligner::create(canonical_face_points(synth));
  ASSERT_TRUE(aligner.ok());
  // A flat wall 300 mm away fills the view but fits no face.
  std::vector<Eigen::Vector3f> wall;
  for (int i = -40; i <= 40; ++i) {
    for (int j = -40; j <= 40; ++j) wall.emplace_back(2.5f * i, 2.5f * j, 300.0f);
  }
  auto a = aligner->align(wall);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_FALSE(a->accepted) << "fitness " << a->fine.fitness;
}

TEST(FaceAlignment, RefusesBadInput) {
  const std::vector<Eigen::Vector3f> two{{0, 0, 300}, {1, 0, 300}};
  EXPECT_FALSE(FaceAligner::create(two).ok());
  const FaceSynthesizer synth(face_model());
  auto aligner = FaceAligner::create(canonical_face_points(synth));
  ASSERT_TRUE(aligner.ok());
  EXPECT_FALSE(aligner->align({}).ok());
}

}  // namespace
}  // namespace sparseface
