// The canonical face recognition aligns every cloud to
// (pipeline/face_alignment.h): the model's mean face (all identity weights
// zero, neutral), at the standard pose, rendered by the sensor's camera and
// thinned to every `pixel_step`-th pixel in both directions. Face surface
// only. The product reads it from a file (models/frnet/canonical_face.ply,
// written by `sparseface gen --canonical-face`), so the device never needs
// the face model.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "synth/synthesizer.h"

namespace sparseface {

std::vector<Eigen::Vector3f> canonical_face_points(const FaceSynthesizer& synth, int pixel_step = 4);

}  // namespace sparseface
