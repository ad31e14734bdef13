// A face from identity and expression weights, and its standard pose.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "synth/expressions.h"
#include "synth/face_model.h"

namespace sparseface {

inline constexpr std::size_t kIdentityModes = 100;

// The protocol's identity weights: the first 100 normals of the generator
// seeded with the identity seed, mode 0 first.
std::vector<double> identity_weights(std::uint64_t identity_seed, std::size_t modes = kIdentityModes);

// Vertices in model axes (mm, y up, z forward).
struct FaceShape {
  std::vector<Eigen::Vector3f> vertices;
  // Nose tip of the identity-only face (neutral + identity, no expression):
  // the point the standard pose puts at (0, 0, 300).
  Eigen::Vector3f placement_nose_tip = Eigen::Vector3f::Zero();
};

// X = neutral + sum_i w_i identity_i + sum_j e_j expression_j.
FaceShape build_face(const FaceModel& model, std::span<const double> identity, const ExpressionWeights& expression);

// Model axes -> camera frame at the standard pose: 180 degrees about x, then
// the placement nose tip moved to (0, 0, 300).
Eigen::Vector3f to_standard_pose(const Eigen::Vector3f& model_point, const Eigen::Vector3f& placement_nose_tip);

}  // namespace sparseface
