// Iterative closest point (Open3D's RegistrationICP, same parts): nearest
// target point for each source point within a maximum distance, a pluggable
// transformation estimator (icp_estimators.h), a robust kernel, optional
// trimming of the worst correspondences, and convergence criteria as a small
// value type. The result is a struct, not a bare matrix.
//
// Realtime: an IcpAligner owns every buffer an alignment needs, sized for a
// full SparseFrame when it is made; align() allocates nothing (an error
// message is the only exception, on the failure path).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "common/result.h"
#include "geometry/icp_estimators.h"
#include "geometry/icp_target.h"
#include "geometry/rigid_transform.h"
#include "geometry/robust_kernel.h"
#include "frames/sparse_frame.h"

namespace sparseface {

// Defaults are PROTOCOLS.md's ICP baseline.
struct IcpCriteria {
  float max_correspondence_distance_mm = 20.0f;
  std::uint32_t max_iterations = 50;
  // Stop when both change by this share of their previous value or less.
  double relative_fitness = 1e-6;
  double relative_rmse = 1e-6;
};

enum class CorrespondenceSearch : std::uint8_t {
  kKdTree,          // the true nearest target point (the protocol's baseline, as Open3D)
  kProjectiveGrid,  // the nearest among the target points in the query's image-cell window (cell_grid.h): for
                    // refinement from a close start
};

struct IcpOptions {
  IcpCriteria criteria;
  CorrespondenceSearch search = CorrespondenceSearch::kKdTree;
  int grid_radius_cells = 1;  // kProjectiveGrid: the window is (2 r + 1)^2 cells
  RobustKernel kernel;
  // Share of the correspondences (the farthest) left out of each estimate,
  // in [0, 1): a trimmed ICP for clouds that only partly overlap.
  double trim_share = 0.0;
};

struct IcpResult {
  RigidTransform transform;           // source -> target, camera coordinates
  double fitness = 0.0;               // correspondences / source points
  double inlier_rmse_mm = 0.0;        // RMS distance over the correspondences
  std::uint32_t iterations = 0;       // estimates applied
  std::uint32_t correspondences = 0;  // within the maximum distance, at the final transform
  bool converged = false;             // stopped by the relative criteria, not by max_iterations or degeneracy
};

// The protocol's initial guess: the translation that moves the source
// centroid onto the target centroid, no rotation.
RigidTransform centroid_initial_guess(std::span<const Eigen::Vector3f> source, const IcpTarget& target);

class IcpAligner {
 public:
  IcpAligner();

  // Aligns `source` to the prepared `target` from `initial`. Errors: an
  // unprepared target, a target without normals for an estimator that needs
  // them, an empty or oversized or non-finite source, invalid options, or no
  // correspondence within the maximum distance at the initial guess.
  Result<IcpResult> align(std::span<const Eigen::Vector3f> source, const IcpTarget& target,
                          const TransformationEstimator& estimator, const IcpOptions& options,
                          const RigidTransform& initial);
  // The same for a frame, which must pass check().
  Result<IcpResult> align(const SparseFrame& source, const IcpTarget& target, const TransformationEstimator& estimator,
                          const IcpOptions& options, const RigidTransform& initial);
  // From the protocol's initial guess.
  Result<IcpResult> align(const SparseFrame& source, const IcpTarget& target, const TransformationEstimator& estimator,
                          const IcpOptions& options = {});

 private:
  struct Evaluation {
    double fitness = 0.0;
    double rmse = 0.0;
  };
  Status load_frame(const SparseFrame& source);
  void move_source(const RigidTransform& t);
  Evaluation find_correspondences(const IcpTarget& target, const IcpOptions& options, float max_distance_sq);
  std::span<const IcpCorrespondence> trimmed(double trim_share);

  std::vector<Eigen::Vector3f> frame_points_;
  std::vector<Eigen::Vector3d> source_;
  std::vector<Eigen::Vector3d> moved_;
  std::vector<IcpCorrespondence> correspondences_;
  std::vector<IcpCorrespondence> trimmed_;
};

}  // namespace sparseface
