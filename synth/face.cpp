#include "synth/face.h"

#include "common/random.h"

namespace sparseface {

std::vector<double> identity_weights(std::uint64_t identity_seed, std::size_t modes) {
  ProtocolRng rng(identity_seed);
  std::vector<double> w(modes);
  for (double& v : w) v = rng.normal();
  return w;
}

FaceShape build_face(const FaceModel& model, std::span<const double> identity, const ExpressionWeights& expression) {
  const std::size_t n = 3 * static_cast<std::size_t>(model.vertex_count);
  // Accumulate in double: 100 modes of float deltas would otherwise round
  // differently depending on summation order.
  std::vector<double> sum(model.neutral.begin(), model.neutral.end());
  const std::size_t modes = std::min<std::size_t>(identity.size(), model.identity_modes);
  for (std::size_t k = 0; k < modes; ++k) {
    const double w = identity[k];
    if (w == 0.0) continue;
    const float* delta = model.identity.data() + k * n;
    for (std::size_t i = 0; i < n; ++i) sum[i] += w * static_cast<double>(delta[i]);
  }
  FaceShape face;
  const std::size_t nose = 3 * static_cast<std::size_t>(model.nose_tip);
  face.placement_nose_tip = Eigen::Vector3d(sum[nose], sum[nose + 1], sum[nose + 2]).cast<float>();
  for (std::size_t e = 0; e < expression.size() && e < model.expression_count; ++e) {
    const double w = expression[e];
    if (w == 0.0) continue;
    const float* delta = model.expression.data() + e * n;
    for (std::size_t i = 0; i < n; ++i) sum[i] += w * static_cast<double>(delta[i]);
  }
  face.vertices.resize(model.vertex_count);
  for (std::size_t v = 0; v < model.vertex_count; ++v) {
    face.vertices[v] = Eigen::Vector3d(sum[3 * v], sum[3 * v + 1], sum[3 * v + 2]).cast<float>();
  }
  return face;
}

Eigen::Vector3f to_standard_pose(const Eigen::Vector3f& p, const Eigen::Vector3f& nose) {
  // Rx(180): (x, y, z) -> (x, -y, -z).
  return {p.x() - nose.x(), -(p.y() - nose.y()), 300.0f - (p.z() - nose.z())};
}

}  // namespace sparseface
