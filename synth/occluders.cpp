#include "synth/occluders.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace sparseface {
namespace {

constexpr std::string_view kNames[] = {"none",  "hand_mouth", "hand_eye", "glasses",  "hair",
                                       "scarf", "hat_brim",   "phone",    "book_edge"};
static_assert(std::size(kNames) == static_cast<std::size_t>(OccluderKind::kCount));

Eigen::Matrix3f rotation_xyz_deg(float rx, float ry, float rz) {
  const float d = std::numbers::pi_v<float> / 180.0f;
  return (Eigen::AngleAxisf(rz * d, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(rx * d, Eigen::Vector3f::UnitX()) *
          Eigen::AngleAxisf(ry * d, Eigen::Vector3f::UnitY()))
      .toRotationMatrix();
}

Eigen::Vector3f landmark_mean(const FaceModel& model, const FaceShape& face, int first, int last) {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (int i = first; i <= last; ++i) sum += face.vertices[model.landmarks68[static_cast<std::size_t>(i)]];
  return sum / static_cast<float>(last - first + 1);
}

// Largest forward (z) coordinate of the face surface near (x, y): where the
// skin is, so an occluder can be put a given distance in front of it.
float surface_front(const FaceModel& model, const FaceShape& face, float x, float y, float radius = 6.0f) {
  float best = std::numeric_limits<float>::lowest();
  for (std::uint32_t v = model.face.begin; v < model.face.end; ++v) {
    const Eigen::Vector3f& p = face.vertices[v];
    if (std::abs(p.x() - x) < radius && std::abs(p.y() - y) < radius) best = std::max(best, p.z());
  }
  return best == std::numeric_limits<float>::lowest() ? face.placement_nose_tip.z() - 30.0f : best;
}

// A closed slab bent around a vertical axis: the band of a cylinder of
// `radius` about the axis (x = 0, z = axis_z), angles [a0, a1] (0 = +z,
// positive towards +x), heights [y0, y1], `thickness` inwards.
TriangleMesh make_curved_slab(float axis_z, float radius, float a0_deg, float a1_deg, float y0, float y1,
                              float thickness, float max_edge_mm) {
  const float d = std::numbers::pi_v<float> / 180.0f;
  const int na = std::max(2, static_cast<int>(std::ceil(radius * (a1_deg - a0_deg) * d / max_edge_mm)));
  const int ny = std::max(2, static_cast<int>(std::ceil((y1 - y0) / max_edge_mm)));
  // Parametrised as a deformed box: x across angles, y across heights, z
  // through the thickness, one grid step per max_edge_mm.
  const float su = static_cast<float>(na) * max_edge_mm, sv = static_cast<float>(ny) * max_edge_mm;
  TriangleMesh box = make_box(Eigen::Vector3f(su / 2, sv / 2, thickness / 2),
                              Eigen::Vector3f(su / 2, sv / 2, thickness / 2), Eigen::Matrix3f::Identity(), max_edge_mm);
  for (Eigen::Vector3f& p : box.vertices) {
    const float angle = (a0_deg + (a1_deg - a0_deg) * p.x() / su) * d;
    const float r = radius - thickness + p.z();  // z = thickness: the outer surface
    const float y = y0 + (y1 - y0) * p.y() / sv;
    p = Eigen::Vector3f(r * std::sin(angle), y, axis_z + r * std::cos(angle));
  }
  return box;
}

}  // namespace

std::string_view to_string(OccluderKind kind) {
  const auto i = static_cast<std::size_t>(kind);
  return i < std::size(kNames) ? kNames[i] : "unknown";
}

std::optional<OccluderKind> parse_occluder(std::string_view name) {
  for (std::size_t i = 0; i < std::size(kNames); ++i) {
    if (kNames[i] == name) return static_cast<OccluderKind>(i);
  }
  return std::nullopt;
}

OccluderJitter draw_occluder_jitter(ProtocolRng& rng) {
  OccluderJitter j;
  for (int a = 0; a < 3; ++a) j.offset_mm[a] = static_cast<float>(rng.uniform(-4.0, 4.0));
  j.roll_deg = static_cast<float>(rng.uniform(-8.0, 8.0));
  return j;
}

void TriangleMesh::append(const TriangleMesh& other) {
  const auto base = static_cast<std::uint32_t>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

TriangleMesh make_ellipsoid(const Eigen::Vector3f& center, const Eigen::Vector3f& radii,
                            const Eigen::Matrix3f& rotation, float max_edge_mm) {
  const float pi = std::numbers::pi_v<float>;
  const float r = radii.maxCoeff();
  const int rings = std::max(6, static_cast<int>(std::ceil(pi * r / max_edge_mm)));
  const int segments = std::max(8, 2 * rings);
  TriangleMesh m;
  // Poles at +-z of the ellipsoid's own axes; rings of latitude in between.
  m.vertices.push_back(center + rotation * Eigen::Vector3f(0, 0, radii.z()));
  for (int i = 1; i < rings; ++i) {
    const float theta = pi * static_cast<float>(i) / static_cast<float>(rings);
    for (int s = 0; s < segments; ++s) {
      const float phi = 2 * pi * static_cast<float>(s) / static_cast<float>(segments);
      const Eigen::Vector3f unit(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      m.vertices.push_back(center + rotation * unit.cwiseProduct(radii));
    }
  }
  m.vertices.push_back(center + rotation * Eigen::Vector3f(0, 0, -radii.z()));
  const auto ring = [segments](int i, int s) {
    return static_cast<std::uint32_t>(1 + (i - 1) * segments + (s % segments));
  };
  const auto south = static_cast<std::uint32_t>(m.vertices.size() - 1);
  for (int s = 0; s < segments; ++s) {
    m.triangles.push_back({0, ring(1, s), ring(1, s + 1)});
    for (int i = 1; i + 1 < rings; ++i) {
      m.triangles.push_back({ring(i, s), ring(i + 1, s), ring(i + 1, s + 1)});
      m.triangles.push_back({ring(i, s), ring(i + 1, s + 1), ring(i, s + 1)});
    }
    m.triangles.push_back({ring(rings - 1, s), south, ring(rings - 1, s + 1)});
  }
  return m;
}

TriangleMesh make_box(const Eigen::Vector3f& center, const Eigen::Vector3f& half, const Eigen::Matrix3f& rotation,
                      float max_edge_mm) {
  TriangleMesh m;
  // Six faces, each a grid; face normal n, in-plane axes u, v with u x v = n
  // so that the winding is counter-clockwise seen from outside.
  const Eigen::Vector3f axes[3] = {Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ()};
  for (int a = 0; a < 3; ++a) {
    for (float side : {1.0f, -1.0f}) {
      const Eigen::Vector3f n = side * axes[a];
      const Eigen::Vector3f u = axes[(a + 1) % 3];
      const Eigen::Vector3f v = n.cross(u);
      const float hu = half.dot(u.cwiseAbs()), hv = half.dot(v.cwiseAbs()), hn = half.dot(n.cwiseAbs());
      const int nu = std::max(1, static_cast<int>(std::ceil(2 * hu / max_edge_mm)));
      const int nv = std::max(1, static_cast<int>(std::ceil(2 * hv / max_edge_mm)));
      const auto base = static_cast<std::uint32_t>(m.vertices.size());
      for (int iv = 0; iv <= nv; ++iv) {
        for (int iu = 0; iu <= nu; ++iu) {
          const Eigen::Vector3f local = hn * n + (-hu + 2 * hu * static_cast<float>(iu) / static_cast<float>(nu)) * u +
                                        (-hv + 2 * hv * static_cast<float>(iv) / static_cast<float>(nv)) * v;
          m.vertices.push_back(center + rotation * local);
        }
      }
      const auto at = [&](int iu, int iv) { return base + static_cast<std::uint32_t>(iv * (nu + 1) + iu); };
      for (int iv = 0; iv < nv; ++iv) {
        for (int iu = 0; iu < nu; ++iu) {
          m.triangles.push_back({at(iu, iv), at(iu + 1, iv), at(iu + 1, iv + 1)});
          m.triangles.push_back({at(iu, iv), at(iu + 1, iv + 1), at(iu, iv + 1)});
        }
      }
    }
  }
  return m;
}

TriangleMesh build_occluder(const FaceModel& model, const FaceShape& face, OccluderKind kind,
                            const OccluderJitter& jitter) {
  // Landmarks (Multi-PIE 68): 36-41 the subject's right eye (-x), 42-47 the
  // left eye, 48-59 the outer lips, 17-26 the brows, 8 the chin.
  const Eigen::Vector3f eye_right = landmark_mean(model, face, 36, 41);
  const Eigen::Vector3f eye_left = landmark_mean(model, face, 42, 47);
  const Eigen::Vector3f mouth = landmark_mean(model, face, 48, 59);
  const Eigen::Vector3f brow = landmark_mean(model, face, 17, 26);
  const Eigen::Vector3f chin = face.vertices[model.landmarks68[8]];
  const Eigen::Vector3f nose = face.placement_nose_tip;
  const Eigen::Matrix3f roll = rotation_xyz_deg(0, 0, jitter.roll_deg);
  const Eigen::Vector3f shift = jitter.offset_mm;

  TriangleMesh mesh;
  switch (kind) {
    case OccluderKind::kNone:
    case OccluderKind::kCount: break;
    case OccluderKind::kHandOverMouth: {
      // The back of a hand: a flattened ellipsoid over mouth and chin.
      const float front = surface_front(model, face, mouth.x(), mouth.y());
      mesh = make_ellipsoid(Eigen::Vector3f(mouth.x(), mouth.y() - 8, front + 22) + shift, Eigen::Vector3f(48, 38, 13),
                            roll);
      break;
    }
    case OccluderKind::kHandOverEye: {
      const float front = surface_front(model, face, eye_right.x(), eye_right.y());
      mesh = make_ellipsoid(Eigen::Vector3f(eye_right.x() - 4, eye_right.y() + 4, front + 24) + shift,
                            Eigen::Vector3f(40, 34, 12), roll);
      break;
    }
    case OccluderKind::kGlasses: {
      // Frames only: rims around each eye, a bridge and the temples (clear
      // lenses pass most of a dot projector's near-infrared light).
      for (const Eigen::Vector3f& eye : {eye_right, eye_left}) {
        const float front = surface_front(model, face, eye.x(), eye.y() + 8);
        const Eigen::Vector3f c(eye.x(), eye.y() + 1, front + 12);
        for (int k = 0; k < 16; ++k) {  // a rim as a ring of small boxes
          const float a = 2 * std::numbers::pi_v<float> * static_cast<float>(k) / 16.0f;
          const Eigen::Vector3f p = c + Eigen::Vector3f(25 * std::cos(a), 17 * std::sin(a), 0);
          const Eigen::Matrix3f r = rotation_xyz_deg(0, 0, a * 180.0f / std::numbers::pi_v<float> + 90.0f);
          mesh.append(make_box(roll * (p - nose) + nose + shift, Eigen::Vector3f(5.2f, 1.6f, 1.8f), roll * r));
        }
        const float side = eye.x() > 0 ? 1.0f : -1.0f;  // temple towards the ear
        mesh.append(make_box(roll * (c + Eigen::Vector3f(side * 27, 6, -40) - nose) + nose + shift,
                             Eigen::Vector3f(1.5f, 2.5f, 40), roll));
      }
      const Eigen::Vector3f bridge = 0.5f * (eye_right + eye_left);
      const float front = surface_front(model, face, bridge.x(), bridge.y());
      mesh.append(make_box(roll * (Eigen::Vector3f(bridge.x(), bridge.y() + 6, front + 6) - nose) + nose + shift,
                           Eigen::Vector3f(8, 1.8f, 1.8f), roll));
      break;
    }
    case OccluderKind::kHairOverForehead: {
      // Strands (thin ellipsoids) hanging over the forehead.
      for (int s = -3; s <= 3; ++s) {
        const float x = 14.0f * static_cast<float>(s);
        const float y = brow.y() + 28;
        const float front = surface_front(model, face, x, y);
        const Eigen::Matrix3f tilt = rotation_xyz_deg(0, 0, 12.0f * static_cast<float>(s) / 3.0f + jitter.roll_deg);
        mesh.append(make_ellipsoid(Eigen::Vector3f(x, y, front + 5) + shift, Eigen::Vector3f(8, 30, 5), tilt));
      }
      break;
    }
    case OccluderKind::kScarf: {
      // A band of cloth around the lower face, from below the chin to the upper lip.
      float radius = 0;
      const float axis_z = nose.z() - 110;
      for (std::uint32_t v = model.face.begin; v < model.face.end; ++v) {
        const Eigen::Vector3f& p = face.vertices[v];
        if (p.y() > chin.y() - 20 && p.y() < mouth.y() + 12 && std::abs(p.x()) < 60) {
          radius = std::max(radius, std::hypot(p.x(), p.z() - axis_z));
        }
      }
      mesh = make_curved_slab(axis_z + shift.z(), radius + 6, -60, 60, chin.y() - 35 + shift.y(),
                              mouth.y() + 4 + shift.y(), 10, 4.0f);
      break;
    }
    case OccluderKind::kHatBrim: {
      // A brim tilted down in front of the forehead: from a frontal sensor
      // it hides the upper forehead, more so when the head pitches down.
      const Eigen::Matrix3f tilt = rotation_xyz_deg(22, 0, jitter.roll_deg);
      mesh = make_ellipsoid(Eigen::Vector3f(0, brow.y() + 12, nose.z() - 35) + shift, Eigen::Vector3f(105, 110, 3),
                            tilt * rotation_xyz_deg(90, 0, 0));
      break;
    }
    case OccluderKind::kPhone: {
      // Held to the subject's right ear, covering that cheek.
      const Eigen::Vector3f c(eye_right.x() - 22, mouth.y() + 18, nose.z() - 45);
      mesh = make_box(c + shift, Eigen::Vector3f(36, 74, 4.5f), rotation_xyz_deg(0, -55, 15 + jitter.roll_deg));
      break;
    }
    case OccluderKind::kBookEdge: {
      // The corner of a book raised in front of the lower left of the face.
      const Eigen::Vector3f c(mouth.x() + 70, chin.y() - 60, nose.z() + 15);
      mesh = make_box(c + shift, Eigen::Vector3f(80, 115, 11), rotation_xyz_deg(0, 0, 25 + jitter.roll_deg));
      break;
    }
  }
  return mesh;
}

}  // namespace sparseface
