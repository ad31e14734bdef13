// The morphable face model (ICT Face Model Light, ../shared/facemodel):
// X = neutral + sum_i w_i identity_i + sum_j e_j expression_j, in model
// axes (mm, y up, z forward). Loading checks every size against the JSON
// and the SHA-256 of the binary, so a truncated or altered copy is refused
// instead of producing subtly wrong faces.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/result.h"

namespace sparseface {

struct VertexRange {
  std::uint32_t begin = 0;
  std::uint32_t end = 0;  // exclusive
  bool contains(std::uint32_t v) const { return v >= begin && v < end; }
};

struct FaceModel {
  std::uint32_t vertex_count = 0;
  std::uint32_t triangle_count = 0;
  std::uint32_t identity_modes = 0;
  std::uint32_t expression_count = 0;

  std::vector<float> neutral;            // [V][3]
  std::vector<std::uint32_t> triangles;  // [T][3], counter-clockwise from outside
  std::vector<float> identity;           // [K][V][3] deltas
  std::vector<float> expression;         // [E][V][3] deltas
  std::vector<std::string> expression_names;

  VertexRange face, head_neck, eyeball_left, eyeball_right;
  std::array<std::uint32_t, 68> landmarks68{};
  std::uint32_t nose_tip = 0;
  std::string sha256;

  // Index of an expression by name (e.g. "jawOpen"), if the model has it.
  std::optional<std::uint32_t> expression_index(const std::string& name) const;
};

// The directory to read the model from: an explicit path if given, else
// $SPARSEFACE_FACEMODEL, else the build's default (../shared/facemodel
// beside the checkout).
std::filesystem::path resolve_facemodel_dir(const std::optional<std::filesystem::path>& explicit_dir);

// Loads and verifies ict_face_light.json + ict_face_light.bin from `dir`.
Result<FaceModel> load_face_model(const std::filesystem::path& dir);

}  // namespace sparseface
