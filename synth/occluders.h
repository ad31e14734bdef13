// Occluders: rigid surfaces between the face and the sensor that hide part
// of the face in every frame of a sequence (a hand, glasses, hair, ...).
// Each is a closed triangle mesh built in model axes around landmarks of the
// face it occludes, so it moves rigidly with the head.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "synth/face.h"
#include "common/random.h"

namespace sparseface {

enum class OccluderKind : std::uint8_t {
  kNone,
  kHandOverMouth,
  kHandOverEye,
  kGlasses,
  kHairOverForehead,
  kScarf,
  kHatBrim,
  kPhone,
  kBookEdge,
  kCount
};

std::string_view to_string(OccluderKind kind);
std::optional<OccluderKind> parse_occluder(std::string_view name);

// Small random placement changes so that two scans with the same occluder
// differ, as two real photos would: translation and a roll about the view axis.
struct OccluderJitter {
  Eigen::Vector3f offset_mm = Eigen::Vector3f::Zero();
  float roll_deg = 0.0f;
};
OccluderJitter draw_occluder_jitter(ProtocolRng& rng);

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise from outside
  void append(const TriangleMesh& other);
};

// The occluder in model axes for this face (its landmarks place it).
TriangleMesh build_occluder(const FaceModel& model, const FaceShape& face, OccluderKind kind,
                            const OccluderJitter& jitter);

// Primitive closed meshes (exposed for tests): edges at most about `max_edge_mm`.
TriangleMesh make_ellipsoid(const Eigen::Vector3f& center, const Eigen::Vector3f& radii,
                            const Eigen::Matrix3f& rotation, float max_edge_mm = 4.0f);
TriangleMesh make_box(const Eigen::Vector3f& center, const Eigen::Vector3f& half_extents,
                      const Eigen::Matrix3f& rotation, float max_edge_mm = 4.0f);

}  // namespace sparseface
