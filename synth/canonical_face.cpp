#include "synth/canonical_face.h"

namespace sparseface {

std::vector<Eigen::Vector3f> canonical_face_points(const FaceSynthesizer& synth, int pixel_step) {
  ScanSpec spec;
  spec.identity = std::vector<double>(synth.model().identity_modes, 0.0);
  const DenseScan dense = synth.dense_scan(synth.prepare(spec), HeadPose{});
  std::vector<Eigen::Vector3f> out;
  const int step = std::max(pixel_step, 1);
  for (std::size_t k = 0; k < dense.size(); ++k) {
    if (dense.surface[k] != Surface::kFace) continue;
    // Pixel indices are signed, measured from the principal point.
    if (((dense.pixel_i[k] % step) + step) % step != 0 || ((dense.pixel_j[k] % step) + step) % step != 0) continue;
    out.push_back(dense.points[k]);
  }
  return out;
}

}  // namespace sparseface
