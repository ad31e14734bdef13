#include "pipeline/face_alignment.h"

#include <string>

namespace sparseface {

FaceAligner::FaceAligner(FaceAlignmentOptions options) : options_(std::move(options)) {
  thinned_.reserve(options_.max_points);
}

Result<FaceAligner> FaceAligner::create(std::span<const Eigen::Vector3f> canonical_face, FaceAlignmentOptions options) {
  if (options.max_points < 3 || options.max_points > kSparseFrameCapacity) {
    return Error{ErrorCode::kInvalidArgument,
                 "face alignment: max_points must be 3.." + std::to_string(kSparseFrameCapacity)};
  }
  FaceAligner aligner(std::move(options));
  if (Status s = aligner.target_.prepare(canonical_face, /*with_normals=*/true); !s) {
    return Error{s.error().code, "face alignment: canonical face: " + s.error().message};
  }
  return aligner;
}

Result<FaceAlignment> FaceAligner::align(std::span<const Eigen::Vector3f> cloud) {
  if (cloud.empty()) return Error{ErrorCode::kInvalidArgument, "face alignment: empty cloud"};
  // Thin by a regular stride: every part of the face keeps its share of points.
  std::span<const Eigen::Vector3f> source = cloud;
  if (cloud.size() > options_.max_points) {
    thinned_.clear();
    const std::size_t n = options_.max_points;
    for (std::size_t i = 0; i < n; ++i) thinned_.push_back(cloud[i * cloud.size() / n]);
    source = thinned_;
  }
  FaceAlignment out;
  auto coarse = aligner_.align(source, target_, estimator_, options_.coarse, centroid_initial_guess(source, target_));
  if (!coarse) return Error{coarse.error().code, "face alignment (coarse): " + coarse.error().message};
  out.coarse = *coarse;
  auto fine = aligner_.align(source, target_, estimator_, options_.fine, coarse->transform);
  if (!fine) return Error{fine.error().code, "face alignment (fine): " + fine.error().message};
  out.fine = *fine;
  out.to_canonical = fine->transform;
  out.accepted = fine->fitness >= options_.min_fitness;
  return out;
}

}  // namespace sparseface
