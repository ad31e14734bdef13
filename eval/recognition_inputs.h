// FRNet's inputs for one recognition-set entry, in every setting of
// PROTOCOLS.md ("Recognition"), made by the product's own code: the burst is
// registered and fused by pipeline/burst_registration.h (DRNet), and every
// cloud is aligned and rendered by pipeline/canonical_map.h.
//   F: the fused burst.   H: the dense scan.   L: the reference frame alone.
//   S: the 6 frames as 6 channels, each rendered with the reference frame's
//      canonical alignment (no registration between frames).
// Training data (the Python bindings) and `sparseface eval recognition` both
// use this class.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "common/result.h"
#include "pipeline/burst_registration.h"
#include "pipeline/canonical_map.h"
#include "pipeline/nn_inference_network.h"
#include "synth/recognition_sets.h"

namespace sparseface::eval {

// How a cloud is posed before it is rendered: aligned to the canonical face
// (what the product does), or only moved so that its centroid sits a fixed
// depth behind the map's centre, as the sensor saw it (the ablation of
// models/frnet/README.md: pose augmentation alone).
enum class PoseHandling : std::uint8_t { kCanonical, kCentroid };

struct RecognitionInputOptions {
  PoseHandling pose = PoseHandling::kCanonical;
  std::filesystem::path drnet_model;  // empty: default_drnet_model()
  NetworkPrecision drnet_precision = NetworkPrecision::kInt8;
  std::filesystem::path canonical_face;  // empty: default_canonical_face()
  RecognitionMapOptions map{};
  bool dense = true;     // make H (a dense render costs about as much as the burst)
  bool sequence = true;  // make F, L and S
};

// models/frnet/canonical_face.ply in this source tree, or SPARSEFACE_CANONICAL_FACE.
std::filesystem::path default_canonical_face();

struct RecognitionInputs {
  std::vector<float> fused, dense, single;  // one plane each
  std::vector<float> stacked;               // frames x plane
  BurstResult burst;
  CanonicalMap fused_map, dense_map, single_map;
  std::size_t fused_points = 0;
};

class RecognitionInputBuilder {
 public:
  static Result<RecognitionInputBuilder> create(const FaceSynthesizer& synth, RecognitionInputOptions options = {});

  // A burst the registration rejects still gets an F map, from its
  // reference frame alone (burst.verdict says so): the product would refuse
  // such an attempt, and evaluation counts it as a failure.
  Status build(const RecognitionEntry& entry, RecognitionInputs& out);

  std::size_t plane_size() const { return mapper_.plane_size(); }
  const RecognitionInputOptions& options() const { return options_; }

 private:
  RecognitionInputBuilder(const FaceSynthesizer& synth, RecognitionInputOptions options, BurstRegistration burst,
                          FaceAligner aligner, RecognitionMapper mapper);

  Result<CanonicalMap> render(std::span<const Eigen::Vector3f> cloud, std::span<float> out);

  const FaceSynthesizer* synth_;
  RecognitionInputOptions options_;
  BurstRegistration burst_;
  FaceAligner aligner_;
  RecognitionMapper mapper_;
  FusedCloud cloud_;
};

}  // namespace sparseface::eval
