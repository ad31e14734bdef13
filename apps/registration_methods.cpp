#include "apps/registration_methods.h"


#include "apps/registration_icp.h"
#ifdef SPARSEFACE_HAVE_OPEN3D
#include "apps/registration_open3d.h"
#endif

namespace sparseface::apps {
namespace {

// The few ICP iterations after a point-to-point pass: the pattern a network
// pass followed by ICP uses; here it shows what the refinement adds.
std::unique_ptr<RegistrationMethod> make_icp_point_refined() {
  return make_icp_refined_method(make_icp_point_method(), 5);
}

constexpr RegistrationMethodEntry kMethods[] = {
    {"icp-point", "ICP point-to-point (ours), the protocol's baseline settings", make_icp_point_method},
    {"icp-plane", "ICP point-to-plane (ours), the protocol's baseline settings", make_icp_plane_method},
    {"icp-point+icp", "ICP point-to-point, then 5 point-to-plane iterations on the cell grid (ours)",
     make_icp_point_refined},
#ifdef SPARSEFACE_HAVE_OPEN3D
    {"open3d-point", "Open3D 0.16 RegistrationICP point-to-point, the protocol's baseline settings",
     make_open3d_point_method},
    {"open3d-plane", "Open3D 0.16 RegistrationICP point-to-plane, the protocol's baseline settings",
     make_open3d_plane_method},
#endif
};

}  // namespace

std::span<const RegistrationMethodEntry> registration_methods() { return kMethods; }

Result<std::vector<std::unique_ptr<RegistrationMethod>>> make_registration_methods(
    const std::vector<std::string>& names) {
  std::vector<std::unique_ptr<RegistrationMethod>> out;
  if (names.empty()) {
    for (const RegistrationMethodEntry& e : kMethods) out.push_back(e.make());
    return out;
  }
  for (const std::string& name : names) {
    const RegistrationMethodEntry* found = nullptr;
    for (const RegistrationMethodEntry& e : kMethods) {
      if (e.name == name) found = &e;
    }
    if (found == nullptr) {
      std::string known;
      for (const RegistrationMethodEntry& e : kMethods) known += (known.empty() ? "" : ", ") + std::string(e.name);
      return Error{ErrorCode::kInvalidArgument, "unknown registration method '" + name + "' (this build has: " + known + ")"};
    }
    out.push_back(found->make());
  }
  return out;
}

}  // namespace sparseface::apps
