// The registration methods `sparseface eval registration` compares
// (PROTOCOLS.md, "Registration"): one interface, one class per method, and
// one table that names them. A new method is a class with a factory and
// one line in the table in registration_methods.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "geometry/rigid_transform.h"
#include "frames/sparse_frame.h"

namespace sparseface::eval {

class RegistrationMethod {
 public:
  virtual ~RegistrationMethod() = default;
  virtual std::string_view name() const = 0;
  // The transform that maps source points onto target points, in camera
  // coordinates (x_target = R x_source + t). Everything a method needs to
  // compute from the two frames (a KD-tree, normals, coordinate maps) is
  // computed here, so that the time around this call is the method's time.
  // An error counts as a failure of the method on that pair.
  virtual Result<RigidTransform> register_pair(const SparseFrame& source, const SparseFrame& target) = 0;
};

// What a method may need from the command line: the trained networks.
struct MethodContext {
  std::filesystem::path drnet_model;  // nn/ model file with an int8 section (models/drnet/)
  // The DRNet methods' ICP refinement, when not the pipeline's defaults
  // (pipeline/frame_registration.h), for tuning on validation seeds.
  std::optional<std::uint32_t> refine_iterations;
  std::optional<float> refine_distance_mm;
  std::optional<bool> refine_grid;  // cell-grid correspondences instead of the KD-tree
};

// The default DRNet model: SPARSEFACE_DRNET_MODEL, else the one committed
// in models/drnet/ of the source tree this binary was built from.
std::filesystem::path default_drnet_model();

struct RegistrationMethodEntry {
  std::string_view name;
  std::string_view description;
  // An error (a missing or damaged model file, say) names the method and why.
  Result<std::unique_ptr<RegistrationMethod>> (*make)(const MethodContext& context);
};

// Every method this build has, in the order the evaluation lists them.
std::span<const RegistrationMethodEntry> registration_methods();

// The named methods (every method when `names` is empty), or
// kInvalidArgument naming the unknown one and the known ones.
Result<std::vector<std::unique_ptr<RegistrationMethod>>> make_registration_methods(
    const std::vector<std::string>& names, const MethodContext& context = {default_drnet_model(), {}, {}, {}});

}  // namespace sparseface::eval
