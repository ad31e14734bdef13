#include "pipeline/drnet_registration.h"

#include <cmath>
#include <cstring>
#include <string>

#include "geometry/frame_points.h"

namespace sparseface {

RigidTransform drnet_output_transform(std::span<const float> output, const Eigen::Vector3d& centroid) {
  Quaternion q{static_cast<double>(output[0]), static_cast<double>(output[1]), static_cast<double>(output[2]),
               static_cast<double>(output[3])};
  const double norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  // A network that outputs (0, 0, 0, 0) has no rotation to give; identity
  // is the honest reading (the quality check then judges the result).
  q = norm > 1e-12 ? Quaternion{q.w / norm, q.x / norm, q.y / norm, q.z / norm} : Quaternion{};
  const Eigen::Vector3d t(static_cast<double>(output[4]), static_cast<double>(output[5]),
                          static_cast<double>(output[6]));
  return RigidTransform::about_pivot(q.canonical(), centroid, t);
}

DrnetRegistration::DrnetRegistration(std::unique_ptr<InferenceNetwork> network, DrnetOptions options)
    : network_(std::move(network)), options_(options) {
  geometry_.width = geometry_.height = options_.map_size;
  geometry_.pixel_mm = options_.map_extent_mm / static_cast<float>(options_.map_size);
  source_points_.reserve(kSparseFrameCapacity);
  moved_points_.reserve(kSparseFrameCapacity);
  input_.assign(6 * static_cast<std::size_t>(options_.map_size) * static_cast<std::size_t>(options_.map_size), 0.0f);
}

Result<DrnetRegistration> DrnetRegistration::create(std::unique_ptr<InferenceNetwork> network, DrnetOptions options) {
  if (!network) return Error{ErrorCode::kInvalidArgument, "DRNet: no network"};
  if (options.map_size < 8 || options.map_size > 1024 || !(options.map_extent_mm > 0.0f))
    return Error{ErrorCode::kInvalidArgument, "DRNet: map size must be 8..1024 and extent positive"};
  if (options.passes < 1 || options.passes > 2)
    return Error{ErrorCode::kInvalidArgument, "DRNet: passes must be 1 or 2"};
  const std::size_t plane = static_cast<std::size_t>(options.map_size) * static_cast<std::size_t>(options.map_size);
  if (network->input_size() != 6 * plane)
    return Error{ErrorCode::kInvalidArgument, "DRNet: the network takes " + std::to_string(network->input_size()) +
                                                  " inputs, the maps give 6 x " + std::to_string(options.map_size) +
                                                  "^2"};
  if (network->output_size() != 7)
    return Error{ErrorCode::kInvalidArgument,
                 "DRNet: the network gives " + std::to_string(network->output_size()) + " outputs, not 7"};
  return DrnetRegistration(std::move(network), options);
}

Status DrnetRegistration::set_target(const SparseFrame& target) {
  has_target_ = false;
  if (target.count == 0 || target.count > kSparseFrameCapacity)
    return Error{ErrorCode::kInvalidArgument, "DRNet: the target frame has no usable points"};
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::uint32_t i = 0; i < target.count; ++i)
    sum += Eigen::Vector3d(target.xyz[i][0], target.xyz[i][1], target.xyz[i][2]);
  centroid_ = sum / static_cast<double>(target.count);
  geometry_.center = centroid_.cast<float>();
  frame_points(target, moved_points_);
  make_coordinate_map(moved_points_, geometry_, options_.fill, map_, scratch_);
  const std::size_t plane = map_.x.size();
  std::memcpy(input_.data() + 3 * plane, map_.x.data(), plane * sizeof(float));
  std::memcpy(input_.data() + 4 * plane, map_.y.data(), plane * sizeof(float));
  std::memcpy(input_.data() + 5 * plane, map_.z.data(), plane * sizeof(float));
  has_target_ = true;
  return ok_status();
}

void DrnetRegistration::write_source_planes() {
  make_coordinate_map(moved_points_, geometry_, options_.fill, map_, scratch_);
  const std::size_t plane = map_.x.size();
  std::memcpy(input_.data(), map_.x.data(), plane * sizeof(float));
  std::memcpy(input_.data() + plane, map_.y.data(), plane * sizeof(float));
  std::memcpy(input_.data() + 2 * plane, map_.z.data(), plane * sizeof(float));
}

Result<RigidTransform> DrnetRegistration::run_pass() {
  write_source_planes();
  auto out = network_->run(input_);
  if (!out) return out.error();
  for (float v : *out)
    if (!std::isfinite(v)) return Error{ErrorCode::kCorrupt, "DRNet: the network output is not finite"};
  return drnet_output_transform(*out, centroid_);
}

Result<DrnetEstimate> DrnetRegistration::register_source(const SparseFrame& source) {
  if (!has_target_) return Error{ErrorCode::kInvalidArgument, "DRNet: set_target first"};
  if (source.count == 0 || source.count > kSparseFrameCapacity)
    return Error{ErrorCode::kInvalidArgument, "DRNet: the source frame has no usable points"};
  frame_points(source, source_points_);
  moved_points_ = source_points_;
  DrnetEstimate estimate;
  for (int pass = 0; pass < options_.passes; ++pass) {
    auto delta = run_pass();
    if (!delta) return delta.error();
    estimate.pass_delta[pass] = *delta;
    estimate.transform = *delta * estimate.transform;
    estimate.passes = pass + 1;
    if (pass + 1 < options_.passes) {
      const Eigen::Matrix3f r = estimate.transform.rotation.matrix().cast<float>();
      const Eigen::Vector3f t = estimate.transform.translation.cast<float>();
      for (std::size_t i = 0; i < source_points_.size(); ++i) moved_points_[i] = r * source_points_[i] + t;
    }
  }
  return estimate;
}

}  // namespace sparseface
