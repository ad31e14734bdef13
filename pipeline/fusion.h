// Fusion of a registered burst: every frame's points moved into the
// reference frame's coordinates and put together (a union), then the paper's
// denoising: for each point, the mean depth z_mean of its neighbours within
// 3 mm; where |z - z_mean| > 2 mm the point's z becomes z_mean.
//
// "Within 3 mm" is measured across the line of sight (in x and y), not in 3D:
// sensor noise moves a point along its ray, nearly along z, so a point 4 mm
// too deep has no 3D neighbours within 3 mm and would never be corrected,
// while its lateral neighbours are exactly the points that see the same patch
// of skin. A point with no lateral neighbour is kept as it is (nothing to
// compare with). Every z_mean is computed from the fused depths before any is
// changed, so the result does not depend on the order of the points.
//
// Neighbours are found with a uniform grid over x, y whose cells are at least
// the radius wide (3 x 3 cells cover every neighbour), built by a counting
// sort: no tree, and after construction no allocation.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "common/result.h"
#include "geometry/rigid_transform.h"
#include "frames/sparse_frame.h"

namespace sparseface {

struct FusionOptions {
  float neighbour_radius_mm = 3.0f;  // the paper's 3 mm
  float z_tolerance_mm = 2.0f;       // the paper's |z - z_mean| > 2
  bool denoise = true;
};

struct FusedCloud {
  std::vector<Eigen::Vector3f> points;  // reference camera frame, mm
  std::vector<std::uint8_t> frame;      // which input frame each point came from
  std::vector<std::uint8_t> flags;      // the point's PointFlag bits (ground truth in synthetic data)
  std::uint32_t denoised = 0;           // points whose z the denoising replaced
};

class Fuser {
 public:
  // Capacity: the largest burst it will be given (frames of up to
  // kSparseFrameCapacity points each); all buffers are reserved here.
  explicit Fuser(std::size_t max_frames = 6, FusionOptions options = {});

  // frames[k] moved by to_reference[k] (identity for the reference itself).
  // Errors (the cloud is left empty): sizes differ, too many frames, a frame
  // with a bad count. Frames are assumed checked at the boundary (check()).
  Status fuse(std::span<const SparseFrame* const> frames, std::span<const RigidTransform> to_reference,
              FusedCloud& out);

  // The denoising step alone, in place (fuse() calls it when options.denoise).
  void denoise(FusedCloud& cloud);

  const FusionOptions& options() const { return options_; }

 private:
  FusionOptions options_;
  std::size_t max_points_;
  std::vector<std::uint32_t> cell_start_;  // counting sort of points by lateral cell
  std::vector<std::uint32_t> sorted_;
  std::vector<std::uint32_t> cell_of_;
  std::vector<float> z_mean_;
  std::vector<std::uint8_t> has_mean_;
};

}  // namespace sparseface
