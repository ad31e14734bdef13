#include "eval/recognition_inputs.h"

#include <cstdlib>

#include "eval/registration_methods.h"
#include "geometry/frame_points.h"
#include "io/ply.h"

namespace sparseface::eval {

std::filesystem::path default_canonical_face() {
  if (const char* env = std::getenv("SPARSEFACE_CANONICAL_FACE"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models" / "frnet" / "canonical_face.ply";
}

RecognitionInputBuilder::RecognitionInputBuilder(const FaceSynthesizer& synth, RecognitionInputOptions options,
                                                 BurstRegistration burst, FaceAligner aligner, RecognitionMapper mapper)
    : synth_(&synth),
      options_(std::move(options)),
      burst_(std::move(burst)),
      aligner_(std::move(aligner)),
      mapper_(std::move(mapper)) {}

Result<RecognitionInputBuilder> RecognitionInputBuilder::create(const FaceSynthesizer& synth,
                                                                RecognitionInputOptions options) {
  if (options.drnet_model.empty()) options.drnet_model = default_drnet_model();
  if (options.canonical_face.empty()) options.canonical_face = default_canonical_face();
  auto network = open_inference_network(options.drnet_model, options.drnet_precision);
  if (!network) return Error{network.error().code, options.drnet_model.string() + ": " + network.error().message};
  auto burst = BurstRegistration::create(std::move(network).value());
  if (!burst) return burst.error();
  auto face = read_ply_points(options.canonical_face);
  if (!face) return Error{face.error().code, options.canonical_face.string() + ": " + face.error().message};
  auto aligner = FaceAligner::create(*face);
  if (!aligner) return aligner.error();
  auto mapper = RecognitionMapper::create(options.map);
  if (!mapper) return mapper.error();
  return RecognitionInputBuilder(synth, std::move(options), std::move(burst).value(), std::move(aligner).value(),
                                 std::move(mapper).value());
}

// For kCentroid: the face's centroid lies about this far behind its nose tip.
constexpr double kCentroidBehindNoseMm = 25.0;

Result<CanonicalMap> RecognitionInputBuilder::render(std::span<const Eigen::Vector3f> cloud, std::span<float> out) {
  if (options_.pose == PoseHandling::kCanonical) return render_canonical_map(aligner_, mapper_, cloud, out);
  if (cloud.empty()) return Error{ErrorCode::kInvalidArgument, "empty cloud"};
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : cloud) centroid += p.cast<double>();
  centroid /= static_cast<double>(cloud.size());
  CanonicalMap map;
  map.alignment.to_canonical.translation =
      mapper_.options().center.cast<double>() + Eigen::Vector3d(0.0, 0.0, kCentroidBehindNoseMm) - centroid;
  map.alignment.accepted = true;
  auto measured = mapper_.render(cloud, map.alignment.to_canonical, out);
  if (!measured) return measured.error();
  map.measured_pixels = *measured;
  return map;
}

Status RecognitionInputBuilder::build(const RecognitionEntry& entry, RecognitionInputs& out) {
  const std::size_t plane = mapper_.plane_size();
  if (options_.dense) {
    const DenseScan dense = make_recognition_dense_scan(*synth_, entry);
    out.dense.assign(plane, 0.0f);
    auto map = render(dense.points, out.dense);
    if (!map) return Error{map.error().code, "H: " + map.error().message};
    out.dense_map = *map;
  }
  if (!options_.sequence) return ok_status();
  auto sequence = make_recognition_sequence(*synth_, entry);
  if (!sequence) return sequence.error();
  const std::vector<SparseFrame>& frames = sequence->frames;

  auto burst = burst_.run(frames, cloud_);
  if (!burst) return Error{burst.error().code, "F: " + burst.error().message};
  out.burst = *burst;
  const std::vector<Eigen::Vector3f> reference = frame_points(frames[0]);
  std::span<const Eigen::Vector3f> fused = cloud_.points;
  if (burst->verdict != BurstVerdict::kFused) fused = reference;
  out.fused_points = fused.size();
  out.fused.assign(plane, 0.0f);
  auto fused_map = render(fused, out.fused);
  if (!fused_map) return Error{fused_map.error().code, "F: " + fused_map.error().message};
  out.fused_map = *fused_map;

  out.single.assign(plane, 0.0f);
  auto single_map = render(reference, out.single);
  if (!single_map) return Error{single_map.error().code, "L: " + single_map.error().message};
  out.single_map = *single_map;

  // S: every frame with the reference frame's alignment, no registration.
  out.stacked.assign(frames.size() * plane, 0.0f);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::vector<Eigen::Vector3f> points = frame_points(frames[k]);
    auto m =
        mapper_.render(points, single_map->alignment.to_canonical, std::span(out.stacked).subspan(k * plane, plane));
    if (!m) return Error{m.error().code, "S: " + m.error().message};
  }
  return ok_status();
}

}  // namespace sparseface::eval
