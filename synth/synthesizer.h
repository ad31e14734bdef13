// FaceSynthesizer: identity + expression + occluder -> dense scans and
// sparse frames at any head pose, exactly as PROTOCOLS.md prescribes.
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "common/result.h"
#include "synth/expressions.h"
#include "synth/face.h"
#include "synth/face_model.h"
#include "synth/occluders.h"
#include "io/records.h"
#include "synth/render.h"
#include "synth/sparse.h"

namespace sparseface {

struct SynthOptions {
  PinholeCamera camera;
  SparseSamplingOptions sampling;
  double crop_radius_mm = 95.0;  // triangles with all three vertices this close to the placement nose tip
};

// What one scan j of one identity looks like before any head pose.
struct ScanSpec {
  std::uint64_t identity_seed = 0;
  std::uint32_t scan = 0;
  // Replaces the seed's identity weights when set (all zero: the mean face).
  std::optional<std::vector<double>> identity;
  ExpressionWeights expression;  // empty: neutral
  OccluderKind occluder = OccluderKind::kNone;
  OccluderJitter occluder_jitter;
};

// The cropped face (and occluder) at the standard pose, camera frame.
struct PreparedScan {
  std::uint64_t identity_seed = 0;
  std::uint32_t scan = 0;
  RenderMesh mesh;
};

class FaceSynthesizer {
 public:
  explicit FaceSynthesizer(const FaceModel& model, SynthOptions options = {});

  const FaceModel& model() const { return model_; }
  const SynthOptions& options() const { return options_; }
  const std::vector<ExpressionMode>& expression_modes() const { return modes_; }

  PreparedScan prepare(const ScanSpec& spec) const;
  DenseScan dense_scan(const PreparedScan& scan, const HeadPose& pose) const;
  // Frame k of scan j, sampled with the generator of purpose 16 + k.
  Status sparse_frame(const DenseScan& dense, std::uint64_t identity_seed, std::uint32_t scan, std::uint32_t frame,
                      SparseFrame& out) const;
  // One frame per pose, frame k at poses[k].
  Result<SequenceRecord> sequence(const PreparedScan& scan, std::span<const HeadPose> poses) const;

 private:
  const FaceModel& model_;
  SynthOptions options_;
  std::vector<ExpressionMode> modes_;
};

}  // namespace sparseface
