#include "pipeline/face_alignment.h"

#include <string>

namespace sparseface {

FaceAligner::FaceAligner(FaceAlignmentOptions options) : options_(std::move(options)) {
  thinned_.reserve(options_.max_points);
  coarse_.reserve(options_.coarse_points);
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

// Thinned by a regular stride (every part of the face keeps its share of
// points) into `buffer` when the cloud has more than n points.
std::span<const Eigen::Vector3f> FaceAligner::thin(std::span<const Eigen::Vector3f> cloud, std::size_t n,
                                                   std::vector<Eigen::Vector3f>& buffer) {
  if (cloud.size() <= n) return cloud;
  buffer.clear();
  for (std::size_t i = 0; i < n; ++i) buffer.push_back(cloud[i * cloud.size() / n]);
  return buffer;
}

Result<FaceAlignment> FaceAligner::align(std::span<const Eigen::Vector3f> cloud) {
  if (cloud.empty()) return Error{ErrorCode::kInvalidArgument, "face alignment: empty cloud"};
  const std::span<const Eigen::Vector3f> source = thin(cloud, options_.max_points, thinned_);
  const std::span<const Eigen::Vector3f> few = thin(cloud, options_.coarse_points, coarse_);
  FaceAlignment out;
  auto coarse = aligner_.align(few, target_, estimator_, options_.coarse, centroid_initial_guess(few, target_));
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
