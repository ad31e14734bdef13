#include "geometry/icp.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sparseface {
namespace {

// |now - before| <= share * |before|; a value that stays exactly 0 counts as settled.
bool settled(double before, double now, double share) { return std::abs(now - before) <= share * std::abs(before); }

}  // namespace

RigidTransform centroid_initial_guess(std::span<const Eigen::Vector3f> source, const IcpTarget& target) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : source) sum += p.cast<double>();
  RigidTransform t;
  if (!source.empty()) t.translation = target.centroid() - sum / static_cast<double>(source.size());
  return t;
}

IcpAligner::IcpAligner() {
  frame_points_.reserve(kSparseFrameCapacity);
  source_.reserve(kSparseFrameCapacity);
  moved_.reserve(kSparseFrameCapacity);
  correspondences_.reserve(kSparseFrameCapacity);
  trimmed_.reserve(kSparseFrameCapacity);
}

void IcpAligner::move_source(const RigidTransform& t) {
  // Always from the original points: re-applying increments to moved points
  // would accumulate rounding over 50 iterations.
  const Eigen::Matrix3d r = t.rotation.matrix();
  for (std::size_t i = 0; i < source_.size(); ++i) moved_[i] = r * source_[i] + t.translation;
}

IcpAligner::Evaluation IcpAligner::find_correspondences(const IcpTarget& target, const IcpOptions& options,
                                                        float max_distance_sq) {
  correspondences_.clear();
  double sum_sq = 0.0;
  const bool grid = options.search == CorrespondenceSearch::kProjectiveGrid;
  for (std::size_t i = 0; i < moved_.size(); ++i) {
    const Eigen::Vector3f query = moved_[i].cast<float>();
    const std::optional<Neighbor> nearest =
        grid ? target.grid().nearest(query, options.grid_radius_cells) : target.tree().nearest(query);
    if (!nearest || nearest->distance_sq > max_distance_sq) continue;
    correspondences_.push_back({static_cast<std::uint32_t>(i), nearest->index, nearest->distance_sq});
    // Fitness and RMSE in double: near convergence the float distance's
    // rounding would be larger than the 1e-6 relative change we stop at.
    sum_sq += (moved_[i] - target.points()[nearest->index].cast<double>()).squaredNorm();
  }
  Evaluation e;
  if (!correspondences_.empty()) {
    e.fitness = static_cast<double>(correspondences_.size()) / static_cast<double>(moved_.size());
    e.rmse = std::sqrt(sum_sq / static_cast<double>(correspondences_.size()));
  }
  return e;
}

std::span<const IcpCorrespondence> IcpAligner::trimmed(double trim_share) {
  if (trim_share <= 0.0) return correspondences_;
  const auto keep =
      static_cast<std::size_t>(std::ceil((1.0 - trim_share) * static_cast<double>(correspondences_.size())));
  trimmed_.assign(correspondences_.begin(), correspondences_.end());
  if (keep < trimmed_.size()) {
    std::nth_element(
        trimmed_.begin(), trimmed_.begin() + static_cast<std::ptrdiff_t>(keep), trimmed_.end(),
        [](const IcpCorrespondence& a, const IcpCorrespondence& b) { return a.distance_sq < b.distance_sq; });
    trimmed_.resize(keep);
  }
  return trimmed_;
}

Result<IcpResult> IcpAligner::align(std::span<const Eigen::Vector3f> source, const IcpTarget& target,
                                    const TransformationEstimator& estimator, const IcpOptions& options,
                                    const RigidTransform& initial) {
  if (!target.prepared()) return Error{ErrorCode::kInvalidArgument, "ICP: the target is not prepared"};
  if (estimator.needs_target_normals() && !target.has_normals()) {
    return Error{ErrorCode::kInvalidArgument,
                 std::string("ICP: ") + estimator.name() + " needs target normals; prepare the target with them"};
  }
  if (source.empty() || source.size() > kSparseFrameCapacity) {
    return Error{ErrorCode::kInvalidArgument, "ICP: the source has " + std::to_string(source.size()) +
                                                  " points (1 to " + std::to_string(kSparseFrameCapacity) + ")"};
  }
  const IcpCriteria& c = options.criteria;
  if (!(c.max_correspondence_distance_mm > 0.0f) || !std::isfinite(c.max_correspondence_distance_mm) ||
      !(c.relative_fitness >= 0.0) || !(c.relative_rmse >= 0.0) || !(options.trim_share >= 0.0) ||
      !(options.trim_share < 1.0) ||
      (options.kernel.kind != RobustKernelKind::kNone && !(options.kernel.scale_mm > 0.0)) ||
      options.grid_radius_cells < 0 || options.grid_radius_cells > 8) {
    return Error{ErrorCode::kInvalidArgument,
                 "ICP: invalid options (distance and kernel scale > 0, relative criteria >= 0, trim share in [0, 1), "
                 "grid radius 0 to 8 cells)"};
  }
  if (options.search == CorrespondenceSearch::kProjectiveGrid && target.grid().empty()) {
    return Error{ErrorCode::kInvalidArgument,
                 "ICP: the target has no cell grid (not a sparse frame in front of the camera)"};
  }
  source_.resize(source.size());
  moved_.resize(source.size());
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (!source[i].allFinite()) return Error{ErrorCode::kInvalidArgument, "ICP: the source has a non-finite point"};
    source_[i] = source[i].cast<double>();
  }

  const float max_distance_sq = c.max_correspondence_distance_mm * c.max_correspondence_distance_mm;
  IcpResult result;
  result.transform = initial;
  move_source(result.transform);
  Evaluation now = find_correspondences(target, options, max_distance_sq);
  if (correspondences_.empty()) {
    return Error{ErrorCode::kOutOfRange, "ICP: no source point within " +
                                             std::to_string(c.max_correspondence_distance_mm) +
                                             " mm of the target at the initial guess"};
  }
  while (result.iterations < c.max_iterations) {
    const std::span<const IcpCorrespondence> used = trimmed(options.trim_share);
    const std::optional<RigidTransform> step = estimator.estimate(moved_, target, used, options.kernel);
    if (!step) break;  // degenerate: keep the last good estimate, not converged
    const RigidTransform candidate = *step * result.transform;
    move_source(candidate);
    const Evaluation before = now;
    now = find_correspondences(target, options, max_distance_sq);
    if (correspondences_.empty()) {
      // The step threw every point out of reach: undo it.
      move_source(result.transform);
      now = find_correspondences(target, options, max_distance_sq);
      break;
    }
    result.transform = candidate;
    ++result.iterations;
    if (settled(before.fitness, now.fitness, c.relative_fitness) && settled(before.rmse, now.rmse, c.relative_rmse)) {
      result.converged = true;
      break;
    }
  }
  result.fitness = now.fitness;
  result.inlier_rmse_mm = now.rmse;
  result.correspondences = static_cast<std::uint32_t>(correspondences_.size());
  return result;
}

Status IcpAligner::load_frame(const SparseFrame& source) {
  if (const FrameCheck fc = check(source); fc != FrameCheck::kOk) {
    return Error{ErrorCode::kInvalidArgument, std::string("ICP source frame rejected: ") + to_string(fc)};
  }
  frame_points_.resize(source.count);  // within the capacity reserved at construction
  for (std::uint32_t i = 0; i < source.count; ++i) {
    frame_points_[i] = {source.xyz[i][0], source.xyz[i][1], source.xyz[i][2]};
  }
  return ok_status();
}

Result<IcpResult> IcpAligner::align(const SparseFrame& source, const IcpTarget& target,
                                    const TransformationEstimator& estimator, const IcpOptions& options,
                                    const RigidTransform& initial) {
  if (Status s = load_frame(source); !s) return s.error();
  return align(std::span<const Eigen::Vector3f>(frame_points_), target, estimator, options, initial);
}

Result<IcpResult> IcpAligner::align(const SparseFrame& source, const IcpTarget& target,
                                    const TransformationEstimator& estimator, const IcpOptions& options) {
  if (Status s = load_frame(source); !s) return s.error();
  const RigidTransform initial = centroid_initial_guess(frame_points_, target);
  return align(std::span<const Eigen::Vector3f>(frame_points_), target, estimator, options, initial);
}

}  // namespace sparseface
