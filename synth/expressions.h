// Expressions: the protocol's 33 modes for the registration sets, and the
// named expressions of the recognition sets as fixed, documented
// combinations of the model's expression blend shapes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "synth/face_model.h"

namespace sparseface {

// Per-blend-shape weights, one per model expression (E of them).
using ExpressionWeights = std::vector<float>;

// One protocol mode: a blend shape, or an _L/_R pair driven together.
struct ExpressionMode {
  std::string name;                   // the pair's name without its suffix
  std::vector<std::uint32_t> shapes;  // 1 or 2 blend-shape indices
};

// The JSON's expression order, each _L/_R pair merged at the place of its
// first member, PupilDilate left out: 33 modes for the ICT model.
std::vector<ExpressionMode> protocol_expression_modes(const FaceModel& model);

// P = 1 of the registration sets: 1 to 3 distinct modes, weights U[0.2, 0.8].
ExpressionWeights draw_registration_expression(const FaceModel& model, const std::vector<ExpressionMode>& modes,
                                               std::uint64_t identity_seed, std::uint32_t scan);

enum class NamedExpression : std::uint8_t {
  kNeutral,
  kHappy,
  kSurprise,
  kAnger,
  kSadness,
  kDisgust,
  kFear,
  kSmile,
  kBored,
  kHungry,
  kEyesClosed,
  kCount
};

std::string_view to_string(NamedExpression e);
std::optional<NamedExpression> parse_named_expression(std::string_view name);

// The expression at an intensity in [0, 1] (weights scale linearly).
ExpressionWeights named_expression(const FaceModel& model, NamedExpression e, double intensity);

// Every shape weight of a named expression at intensity 1, as (name, weight):
// the documented mapping (also printed by `sparseface gen --list-expressions`).
struct ShapeWeight {
  const char* shape;
  float weight;
};
std::vector<ShapeWeight> named_expression_recipe(NamedExpression e);

}  // namespace sparseface
