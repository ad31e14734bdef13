#include "synth/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sparseface {

DenseScan render_dense_scan(const RenderMesh& mesh, const PinholeCamera& camera) {
  const double f = camera.focal_px;
  constexpr double kMinDepth = 1.0;  // mm; anything closer is behind the lens for our purposes

  std::vector<Eigen::Vector2d> projected(mesh.vertices.size());
  double u_min = std::numeric_limits<double>::max(), u_max = std::numeric_limits<double>::lowest();
  double v_min = u_min, v_max = u_max;
  for (const auto& tri : mesh.triangles) {
    for (std::uint32_t index : tri) {
      const Eigen::Vector3d p = mesh.vertices[index].cast<double>();
      if (p.z() < kMinDepth) continue;
      const Eigen::Vector2d uv(f * p.x() / p.z(), f * p.y() / p.z());
      projected[index] = uv;
      u_min = std::min(u_min, uv.x());
      u_max = std::max(u_max, uv.x());
      v_min = std::min(v_min, uv.y());
      v_max = std::max(v_max, uv.y());
    }
  }
  DenseScan scan;
  if (u_min > u_max) return scan;

  const int i0 = static_cast<int>(std::ceil(u_min)), i1 = static_cast<int>(std::floor(u_max));
  const int j0 = static_cast<int>(std::ceil(v_min)), j1 = static_cast<int>(std::floor(v_max));
  const int width = i1 - i0 + 1, height = j1 - j0 + 1;
  if (width <= 0 || height <= 0) return scan;
  std::vector<double> depth(static_cast<std::size_t>(width) * height, std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> owner(depth.size(), -1);

  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[tri[2]].cast<double>();
    if (a.z() < kMinDepth || b.z() < kMinDepth || c.z() < kMinDepth) continue;
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const double facing = normal.dot(a);  // < 0: the outward normal points towards the camera
    if (!(facing < 0.0)) continue;

    const Eigen::Vector2d pa = projected[tri[0]], pb = projected[tri[1]], pc = projected[tri[2]];
    const double area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
    if (area == 0.0) continue;
    const int ti0 = std::max(i0, static_cast<int>(std::ceil(std::min({pa.x(), pb.x(), pc.x()}))));
    const int ti1 = std::min(i1, static_cast<int>(std::floor(std::max({pa.x(), pb.x(), pc.x()}))));
    const int tj0 = std::max(j0, static_cast<int>(std::ceil(std::min({pa.y(), pb.y(), pc.y()}))));
    const int tj1 = std::min(j1, static_cast<int>(std::floor(std::max({pa.y(), pb.y(), pc.y()}))));
    const double sign = area > 0 ? 1.0 : -1.0;
    for (int j = tj0; j <= tj1; ++j) {
      for (int i = ti0; i <= ti1; ++i) {
        const Eigen::Vector2d q(i, j);
        // Edge functions, all >= 0 inside (pixels on a shared edge land in
        // both triangles; the z-buffer keeps one, so the surface has no holes).
        const double e0 = sign * ((pb - pa).x() * (q - pa).y() - (pb - pa).y() * (q - pa).x());
        const double e1 = sign * ((pc - pb).x() * (q - pb).y() - (pc - pb).y() * (q - pb).x());
        const double e2 = sign * ((pa - pc).x() * (q - pc).y() - (pa - pc).y() * (q - pc).x());
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) continue;
        const Eigen::Vector3d ray(i / f, j / f, 1.0);
        const double z = facing / normal.dot(ray);  // ray-plane intersection: depth along the axis
        const std::size_t px = static_cast<std::size_t>(j - j0) * width + (i - i0);
        if (z > 0.0 && z < depth[px]) {
          depth[px] = z;
          owner[px] = static_cast<std::int32_t>(t);
        }
      }
    }
  }

  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const std::size_t px = static_cast<std::size_t>(j - j0) * width + (i - i0);
      if (owner[px] < 0) continue;
      const double z = depth[px];
      scan.points.emplace_back(static_cast<float>(z * i / f), static_cast<float>(z * j / f), static_cast<float>(z));
      scan.pixel_i.push_back(i);
      scan.pixel_j.push_back(j);
      scan.surface.push_back(mesh.surface[static_cast<std::size_t>(owner[px])]);
      scan.triangle.push_back(static_cast<std::uint32_t>(owner[px]));
    }
  }
  return scan;
}

}  // namespace sparseface
