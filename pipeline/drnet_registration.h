// Learned registration of one sparse frame to a reference frame (DRNet).
//
// The network reads the source and target coordinate maps stacked as six
// planes (source x, y, z, target x, y, z; orthographic maps centred on the
// target's centroid c, values in mm relative to c, see
// geometry/coordinate_map.h) and outputs (qw, qx, qy, qz, tx, ty, tz): the
// motion x_target - c = R (x_source - c) + t of PROTOCOLS.md. The quaternion
// is normalised here (the network's four numbers are only near unit length).
//
// Two passes (the paper's Ours*): the source is moved by the first estimate,
// its map rendered again and the network asked for the remaining motion,
// which is composed onto the first. The target's map and centroid are made
// once per reference (set_target) and reused for every frame of a burst.
//
// After construction nothing allocates: maps, fill scratch, the input planes
// and the moved points are kept at the capacity of one frame.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

#include "common/result.h"
#include "geometry/coordinate_map.h"
#include "geometry/rigid_transform.h"
#include "frames/sparse_frame.h"
#include "pipeline/inference_network.h"

namespace sparseface {

struct DrnetOptions {
  int map_size = 64;             // the shipped network's input (the paper's is 256)
  float map_extent_mm = 200.0f;  // the maps' width and height
  int passes = 2;                // 1 = the paper's Ours, 2 = Ours*
  FillOptions fill{};
};

struct DrnetEstimate {
  RigidTransform transform;      // camera coordinates: source point -> target point
  RigidTransform pass_delta[2];  // each pass's own estimate (about c)
  int passes = 0;
};

class DrnetRegistration {
 public:
  // kInvalidArgument when the network's sizes do not match the options.
  static Result<DrnetRegistration> create(std::unique_ptr<InferenceNetwork> network, DrnetOptions options = {});

  // The reference frame every later source is registered to.
  Status set_target(const SparseFrame& target);
  Result<DrnetEstimate> register_source(const SparseFrame& source);

  const Eigen::Vector3d& target_centroid() const { return centroid_; }
  // The last source's points as register_source read them (for the ICP
  // refinement and the quality check, so the frame is copied once).
  std::span<const Eigen::Vector3f> source_points() const { return source_points_; }
  const DrnetOptions& options() const { return options_; }

 private:
  DrnetRegistration(std::unique_ptr<InferenceNetwork> network, DrnetOptions options);
  // One network pass on the current source points; the estimate about c.
  Result<RigidTransform> run_pass();
  void write_source_planes();

  std::unique_ptr<InferenceNetwork> network_;
  DrnetOptions options_;
  MapGeometry geometry_;
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  bool has_target_ = false;
  std::vector<Eigen::Vector3f> source_points_, moved_points_;
  CoordinateMap map_;
  FillScratch scratch_;
  std::vector<float> input_;  // 6 planes
};

// The network's seven outputs as a motion about c: x -> R (x - c) + c + t.
RigidTransform drnet_output_transform(std::span<const float> output, const Eigen::Vector3d& centroid);

}  // namespace sparseface
