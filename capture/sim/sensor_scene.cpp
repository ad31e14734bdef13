#include "capture/sim/sensor_scene.h"

#include <utility>

#include "synth/registration_sets.h"

namespace sparseface {

RenderMesh sensor_scene(const FaceSynthesizer& synth, std::uint64_t seed, double distance_mm) {
  RenderMesh mesh = synth.prepare(registration_scan_spec(synth, seed, 0)).mesh;
  ProtocolRng rng(scan_seed(seed, 0, static_cast<std::uint32_t>(Purpose::kPoses)));
  HeadPose pose;
  pose.euler.roll = rng.uniform(-5.0, 5.0);
  pose.euler.pitch = rng.uniform(-15.0, 15.0);
  pose.euler.yaw = rng.uniform(-20.0, 20.0);
  pose.translation = Eigen::Vector3d(0.0, 0.0, distance_mm - 300.0);
  return posed_mesh(std::move(mesh), pose);
}

RenderMesh posed_mesh(RenderMesh mesh, const HeadPose& pose) {
  const RigidTransform t = pose.transform();
  for (Eigen::Vector3f& v : mesh.vertices) v = t.apply(v.cast<double>()).cast<float>();
  return mesh;
}

}  // namespace sparseface
