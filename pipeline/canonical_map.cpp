#include "pipeline/canonical_map.h"

namespace sparseface {

Result<CanonicalMap> render_canonical_map(FaceAligner& aligner, RecognitionMapper& mapper,
                                          std::span<const Eigen::Vector3f> cloud, std::span<float> out) {
  auto alignment = aligner.align(cloud);
  if (!alignment) return alignment.error();
  auto measured = mapper.render(cloud, alignment->to_canonical, out);
  if (!measured) return measured.error();
  return CanonicalMap{*alignment, *measured};
}

}  // namespace sparseface
