// A face cloud to FRNet's input in one call: aligned to the canonical face
// (face_alignment.h), then rendered (recognition_map.h). Training data,
// evaluation and the recognition stage all go through here, so what the
// network is trained on is what it sees at run time.
#pragma once

#include <span>

#include "common/result.h"
#include "pipeline/face_alignment.h"
#include "pipeline/recognition_map.h"

namespace sparseface {

struct CanonicalMap {
  FaceAlignment alignment;
  std::size_t measured_pixels = 0;
};

// `out`: mapper.plane_size() floats.
Result<CanonicalMap> render_canonical_map(FaceAligner& aligner, RecognitionMapper& mapper,
                                          std::span<const Eigen::Vector3f> cloud, std::span<float> out);

}  // namespace sparseface
