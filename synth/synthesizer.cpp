#include "synth/synthesizer.h"

#include "common/random.h"

namespace sparseface {
namespace {

const Eigen::Vector3f kPlacement(0.0f, 0.0f, 300.0f);

// Adds the triangles of `mesh` (vertices already in camera frame) that lie
// wholly inside the crop sphere.
void append_cropped(const std::vector<Eigen::Vector3f>& vertices,
                    std::span<const std::array<std::uint32_t, 3>> triangles, Surface surface, double radius,
                    RenderMesh& out) {
  const float r2 = static_cast<float>(radius * radius);
  std::vector<std::int64_t> remap(vertices.size(), -1);
  for (const auto& t : triangles) {
    bool inside = true;
    for (std::uint32_t v : t) inside = inside && (vertices[v] - kPlacement).squaredNorm() <= r2;
    if (!inside) continue;
    std::array<std::uint32_t, 3> mapped{};
    for (int k = 0; k < 3; ++k) {
      std::int64_t& m = remap[t[static_cast<std::size_t>(k)]];
      if (m < 0) {
        m = static_cast<std::int64_t>(out.vertices.size());
        out.vertices.push_back(vertices[t[static_cast<std::size_t>(k)]]);
      }
      mapped[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(m);
    }
    out.triangles.push_back(mapped);
    out.surface.push_back(surface);
  }
}

}  // namespace

FaceSynthesizer::FaceSynthesizer(const FaceModel& model, SynthOptions options)
    : model_(model), options_(options), modes_(protocol_expression_modes(model)) {}

PreparedScan FaceSynthesizer::prepare(const ScanSpec& spec) const {
  const std::vector<double> identity =
      spec.identity ? *spec.identity : identity_weights(spec.identity_seed, model_.identity_modes);
  const ExpressionWeights expression =
      spec.expression.empty() ? ExpressionWeights(model_.expression_count, 0.0f) : spec.expression;
  FaceShape face = build_face(model_, identity, expression);

  PreparedScan prepared{spec.identity_seed, spec.scan, {}};
  std::vector<Eigen::Vector3f> standard(face.vertices.size());
  for (std::size_t v = 0; v < standard.size(); ++v) {
    standard[v] = to_standard_pose(face.vertices[v], face.placement_nose_tip);
  }
  const auto* tri = reinterpret_cast<const std::array<std::uint32_t, 3>*>(model_.triangles.data());
  append_cropped(standard, {tri, model_.triangle_count}, Surface::kFace, options_.crop_radius_mm, prepared.mesh);

  if (spec.occluder != OccluderKind::kNone) {
    TriangleMesh occluder = build_occluder(model_, face, spec.occluder, spec.occluder_jitter);
    for (Eigen::Vector3f& v : occluder.vertices) v = to_standard_pose(v, face.placement_nose_tip);
    append_cropped(occluder.vertices, occluder.triangles, Surface::kOccluder, options_.crop_radius_mm, prepared.mesh);
  }
  return prepared;
}

DenseScan FaceSynthesizer::dense_scan(const PreparedScan& scan, const HeadPose& pose) const {
  RenderMesh posed = scan.mesh;
  const Eigen::Matrix3f r = pose.rotation().matrix().cast<float>();
  const Eigen::Vector3f pivot = kPosePivot.cast<float>();
  const Eigen::Vector3f t = pose.translation.cast<float>();
  for (Eigen::Vector3f& v : posed.vertices) v = r * (v - pivot) + pivot + t;
  return render_dense_scan(posed, options_.camera);
}

Status FaceSynthesizer::sparse_frame(const DenseScan& dense, std::uint64_t identity_seed, std::uint32_t scan,
                                     std::uint32_t frame, SparseFrame& out) const {
  ProtocolRng rng(frame_seed(identity_seed, scan, frame));
  out.sequence_number = frame;
  out.capture_time_ns = 0;
  out.sensor_id = 0;
  out.frame_flags = 0;
  return sample_sparse_frame(dense, options_.camera, options_.sampling, rng, out);
}

Result<SequenceRecord> FaceSynthesizer::sequence(const PreparedScan& scan, std::span<const HeadPose> poses) const {
  SequenceRecord record;
  record.identity_seed = scan.identity_seed;
  record.scan = scan.scan;
  record.poses.assign(poses.begin(), poses.end());
  record.frames.resize(poses.size(), SparseFrame{});
  for (std::uint32_t k = 0; k < poses.size(); ++k) {
    const DenseScan dense = dense_scan(scan, poses[k]);
    if (Status s = sparse_frame(dense, scan.identity_seed, scan.scan, k, record.frames[k]); !s) return s.error();
  }
  return record;
}

}  // namespace sparseface
