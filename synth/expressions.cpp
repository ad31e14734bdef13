#include "synth/expressions.h"

#include <algorithm>
#include <numeric>

#include "common/random.h"

namespace sparseface {
namespace {

bool ends_with(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The named expressions (FACS-like recipes on the ICT/ARKit blend shapes).
// An entry without _L/_R is a single shape; "X_*" means X_L and X_R with the
// same weight. Chosen to look like the expression they are named after in
// the Bosphorus (six basic emotions) and UMBDB (smile, bored, hungry) sets.
struct RecipeEntry {
  const char* shape;  // "_*" suffix: both sides
  float weight;
};

std::vector<RecipeEntry> recipe(NamedExpression e) {
  switch (e) {
    case NamedExpression::kNeutral: return {};
    case NamedExpression::kHappy:  // broad open smile, raised cheeks
      return {{"mouthSmile_*", 1.0f}, {"cheekSquint_*", 0.6f}, {"eyeSquint_*", 0.3f}, {"jawOpen", 0.15f}};
    case NamedExpression::kSurprise:  // dropped jaw, raised brows, wide eyes
      return {{"jawOpen", 0.55f}, {"browInnerUp_*", 1.0f}, {"browOuterUp_*", 0.8f}, {"eyeWide_*", 0.8f}};
    case NamedExpression::kAnger:  // lowered brows, narrowed eyes, pressed lips
      return {{"browDown_*", 1.0f}, {"eyeSquint_*", 0.5f}, {"noseSneer_*", 0.4f}, {"mouthPress_*", 0.6f}};
    case NamedExpression::kSadness:  // inner brows up, mouth corners down
      return {{"browInnerUp_*", 0.8f}, {"mouthFrown_*", 1.0f}, {"mouthShrugLower", 0.4f}, {"eyeSquint_*", 0.2f}};
    case NamedExpression::kDisgust:  // wrinkled nose, raised upper lip
      return {{"noseSneer_*", 1.0f}, {"mouthUpperUp_*", 0.7f}, {"browDown_*", 0.4f}, {"cheekSquint_*", 0.4f}};
    case NamedExpression::kFear:  // brows up, eyes wide, lips stretched
      return {{"browInnerUp_*", 1.0f}, {"eyeWide_*", 1.0f}, {"mouthStretch_*", 0.7f}, {"jawOpen", 0.2f}};
    case NamedExpression::kSmile:  // closed-mouth smile
      return {{"mouthSmile_*", 0.6f}, {"cheekSquint_*", 0.3f}};
    case NamedExpression::kBored:  // heavy lids, slack pressed mouth
      return {{"eyeBlink_*", 0.45f}, {"mouthPress_*", 0.3f}, {"mouthRollLower", 0.2f}, {"browDown_*", 0.15f}};
    case NamedExpression::kHungry:  // lips pushed out and parted (UMBDB "hungry")
      return {{"mouthFunnel", 0.5f}, {"mouthPucker", 0.4f}, {"jawOpen", 0.25f}, {"cheekPuff_*", 0.2f}};
    case NamedExpression::kEyesClosed:  // CASIA's closed eyes
      return {{"eyeBlink_*", 1.0f}};
    case NamedExpression::kCount: break;
  }
  return {};
}

constexpr std::string_view kNames[] = {"neutral", "happy", "surprise", "anger",  "sadness",    "disgust",
                                       "fear",    "smile", "bored",    "hungry", "eyes_closed"};
static_assert(std::size(kNames) == static_cast<std::size_t>(NamedExpression::kCount));

}  // namespace

std::vector<ExpressionMode> protocol_expression_modes(const FaceModel& model) {
  std::vector<ExpressionMode> modes;
  for (std::uint32_t i = 0; i < model.expression_count; ++i) {
    const std::string& name = model.expression_names[i];
    if (name.rfind("PupilDilate", 0) == 0) continue;
    const bool left = ends_with(name, "_L"), right = ends_with(name, "_R");
    if (!left && !right) {
      modes.push_back({name, {i}});
      continue;
    }
    const std::string stem = name.substr(0, name.size() - 2);
    auto existing = std::find_if(modes.begin(), modes.end(), [&](const ExpressionMode& m) { return m.name == stem; });
    if (existing != modes.end()) {
      existing->shapes.push_back(i);
    } else {
      modes.push_back({stem, {i}});
    }
  }
  return modes;
}

ExpressionWeights draw_registration_expression(const FaceModel& model, const std::vector<ExpressionMode>& modes,
                                               std::uint64_t identity_seed, std::uint32_t scan) {
  ProtocolRng rng(scan_seed(identity_seed, scan, static_cast<std::uint32_t>(Purpose::kExpression)));
  const std::uint64_t n = modes.size();
  const std::uint64_t k = 1 + rng.index(3);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  for (std::uint64_t i = 0; i < k; ++i) std::swap(order[i], order[i + rng.index(n - i)]);
  ExpressionWeights weights(model.expression_count, 0.0f);
  for (std::uint64_t i = 0; i < k; ++i) {
    const float w = static_cast<float>(rng.uniform(0.2, 0.8));
    for (std::uint32_t shape : modes[order[i]].shapes) weights[shape] = w;
  }
  return weights;
}

std::string_view to_string(NamedExpression e) {
  const auto i = static_cast<std::size_t>(e);
  return i < std::size(kNames) ? kNames[i] : "unknown";
}

std::optional<NamedExpression> parse_named_expression(std::string_view name) {
  for (std::size_t i = 0; i < std::size(kNames); ++i) {
    if (kNames[i] == name) return static_cast<NamedExpression>(i);
  }
  return std::nullopt;
}

std::vector<ShapeWeight> named_expression_recipe(NamedExpression e) {
  std::vector<ShapeWeight> out;
  for (const RecipeEntry& r : recipe(e)) out.push_back({r.shape, r.weight});
  return out;
}

ExpressionWeights named_expression(const FaceModel& model, NamedExpression e, double intensity) {
  ExpressionWeights weights(model.expression_count, 0.0f);
  for (const RecipeEntry& r : recipe(e)) {
    std::string shape = r.shape;
    const auto apply = [&](const std::string& name) {
      if (auto index = model.expression_index(name))
        weights[*index] = static_cast<float>(static_cast<double>(r.weight) * intensity);
    };
    if (ends_with(shape, "_*")) {
      const std::string stem = shape.substr(0, shape.size() - 2);
      apply(stem + "_L");
      apply(stem + "_R");
    } else {
      apply(shape);
    }
  }
  return weights;
}

}  // namespace sparseface
