#include "pipeline/recognition_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sparseface {

RecognitionMapper::RecognitionMapper(RecognitionMapOptions options) : options_(std::move(options)) {
  const std::size_t n = plane_size();
  depth_sum_.resize(n);
  count_.resize(n);
  measured_.resize(n);
  mask_.resize(n);
  // A first fill sizes the scratch buffers, so render() never grows them.
  std::vector<float> plane(n, 0.0f);
  const std::array<std::span<float>, 1> channels{plane};
  fill_unmeasured(options_.size, options_.size, geometry().pixel_mm, options_.fill, measured_, channels, mask_,
                  scratch_);
}

Result<RecognitionMapper> RecognitionMapper::create(RecognitionMapOptions options) {
  if (options.size < 8 || options.size > 1024) {
    return Error{ErrorCode::kInvalidArgument, "recognition map: size must be 8..1024"};
  }
  if (!(options.extent_mm > 0.0f) || !(options.depth_range_mm > 0.0f)) {
    return Error{ErrorCode::kInvalidArgument, "recognition map: extent and depth range must be positive"};
  }
  return RecognitionMapper(std::move(options));
}

MapGeometry RecognitionMapper::geometry() const {
  MapGeometry g;
  g.width = g.height = options_.size;
  g.pixel_mm = options_.extent_mm / static_cast<float>(options_.size);
  g.center = options_.center;
  return g;
}

Result<std::size_t> RecognitionMapper::render(std::span<const Eigen::Vector3f> points,
                                              const RigidTransform& to_canonical, std::span<float> out) {
  const std::size_t n = plane_size();
  if (out.size() != n) return Error{ErrorCode::kInvalidArgument, "recognition map: output size mismatch"};
  std::fill(depth_sum_.begin(), depth_sum_.end(), 0.0f);
  std::fill(count_.begin(), count_.end(), std::uint16_t{0});
  const MapGeometry g = geometry();
  const Eigen::Matrix3f r = to_canonical.rotation.matrix().cast<float>();
  const Eigen::Vector3f t = to_canonical.translation.cast<float>();
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3f q = r * p + t;
    if (!std::isfinite(q.z())) continue;
    const auto pixel = project_to_pixel(q, g);
    if (!pixel) continue;
    const std::size_t i = static_cast<std::size_t>(pixel->row) * options_.size + pixel->col;
    if (count_[i] == std::numeric_limits<std::uint16_t>::max()) continue;
    depth_sum_[i] += q.z() - g.center.z();
    ++count_[i];
  }
  std::size_t measured = 0;
  for (std::size_t i = 0; i < n; ++i) {
    measured_[i] = count_[i] > 0;
    out[i] = count_[i] > 0 ? depth_sum_[i] / static_cast<float>(count_[i]) : 0.0f;
    measured += measured_[i];
  }
  const std::array<std::span<float>, 1> channels{out};
  fill_unmeasured(options_.size, options_.size, g.pixel_mm, options_.fill, measured_, channels, mask_, scratch_);
  const float range = options_.depth_range_mm;
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = mask_[i] ? std::max(0.0f, (range - out[i]) / range) : 0.0f;
  }
  return measured;
}

}  // namespace sparseface
