// The DoE's dot pattern: pseudo-random dot directions of the projector,
// deterministic from the pattern seed.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "capture/sensor_config.h"

namespace sparseface {

struct DotPattern {
  // Normalised projector coordinates (x / z, y / z) of each dot's ray, in the
  // projector frame (the camera frame moved by the baseline along +x).
  std::vector<Eigen::Vector2d> directions;
};

// Dart throwing on a grid with a minimum spacing over the projector field
// that covers the camera's image at every depth in [min_depth, max_depth].
DotPattern make_dot_pattern(const SensorConfig& config);

}  // namespace sparseface
