#include "eval/registration_methods.h"

#include <cstdlib>

#include "eval/registration_drnet.h"
#include "eval/registration_icp.h"
#ifdef SPARSEFACE_HAVE_OPEN3D
#include "eval/registration_open3d.h"
#endif

namespace sparseface::eval {
namespace {

// The few ICP iterations after a point-to-point pass: the pattern a network
// pass followed by ICP uses; here it shows what the refinement adds.
std::unique_ptr<RegistrationMethod> make_icp_point_refined() {
  return make_icp_refined_method(make_icp_point_method(), 5);
}

// Methods that need nothing from the context.
template <std::unique_ptr<RegistrationMethod> (*Make)()>
Result<std::unique_ptr<RegistrationMethod>> plain(const MethodContext&) {
  return Make();
}

constexpr RegistrationMethodEntry kMethods[] = {
    {"drnet", "DRNet, one pass (the paper's Ours), fp32", make_drnet_method<1, false, NetworkPrecision::kFp32>},
    {"drnet2", "DRNet, two passes (the paper's Ours*), fp32", make_drnet_method<2, false, NetworkPrecision::kFp32>},
    {"drnet2+icp", "DRNet, two passes, then up to 4 point-to-plane ICP iterations, fp32",
     make_drnet_method<2, true, NetworkPrecision::kFp32>},
    {"drnet-int8", "DRNet, one pass, int8", make_drnet_method<1, false, NetworkPrecision::kInt8>},
    {"drnet2-int8", "DRNet, two passes, int8", make_drnet_method<2, false, NetworkPrecision::kInt8>},
    {"drnet2+icp-int8", "DRNet, two passes, then ICP refinement, int8 (what the device runs)",
     make_drnet_method<2, true, NetworkPrecision::kInt8>},
    {"drnet-int8w7", "DRNet, one pass, int8 with 7-bit weights (re-derived at load; AVX2-only CPUs run it faster)",
     make_drnet_method<1, false, NetworkPrecision::kInt8SevenBit>},
    {"drnet2-int8w7", "DRNet, two passes, int8 with 7-bit weights",
     make_drnet_method<2, false, NetworkPrecision::kInt8SevenBit>},
    {"drnet2+icp-int8w7", "DRNet, two passes, then ICP refinement, int8 with 7-bit weights",
     make_drnet_method<2, true, NetworkPrecision::kInt8SevenBit>},
    {"drnet-int8w7a7", "DRNet, one pass, int8 with 7-bit weights and activations (AVX2-only CPUs: faster still)",
     make_drnet_method<1, false, NetworkPrecision::kInt8SevenBitActivations>},
    {"drnet2-int8w7a7", "DRNet, two passes, int8 with 7-bit weights and activations",
     make_drnet_method<2, false, NetworkPrecision::kInt8SevenBitActivations>},
    {"drnet2+icp-int8w7a7", "DRNet, two passes, then ICP refinement, int8 with 7-bit weights and activations",
     make_drnet_method<2, true, NetworkPrecision::kInt8SevenBitActivations>},
    {"icp-point", "ICP point-to-point (ours), the protocol's baseline settings", plain<make_icp_point_method>},
    {"icp-plane", "ICP point-to-plane (ours), the protocol's baseline settings", plain<make_icp_plane_method>},
    {"icp-point+icp", "ICP point-to-point, then 5 point-to-plane iterations on the cell grid (ours)",
     plain<make_icp_point_refined>},
#ifdef SPARSEFACE_HAVE_OPEN3D
    {"open3d-point", "Open3D 0.16 RegistrationICP point-to-point, the protocol's baseline settings",
     plain<make_open3d_point_method>},
    {"open3d-plane", "Open3D 0.16 RegistrationICP point-to-plane, the protocol's baseline settings",
     plain<make_open3d_plane_method>},
#endif
};

}  // namespace

std::span<const RegistrationMethodEntry> registration_methods() { return kMethods; }

std::filesystem::path default_drnet_model() {
  if (const char* env = std::getenv("SPARSEFACE_DRNET_MODEL"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(SPARSEFACE_SOURCE_DIR) / "models" / "drnet" / "drnet.sfnn";
}

Result<std::vector<std::unique_ptr<RegistrationMethod>>> make_registration_methods(
    const std::vector<std::string>& names, const MethodContext& context) {
  std::vector<std::unique_ptr<RegistrationMethod>> out;
  if (names.empty()) {
    for (const RegistrationMethodEntry& e : kMethods) {
      auto m = e.make(context);
      if (!m) return m.error();
      out.push_back(std::move(m).value());
    }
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
      return Error{ErrorCode::kInvalidArgument,
                   "unknown registration method '" + name + "' (this build has: " + known + ")"};
    }
    auto m = found->make(context);
    if (!m) return m.error();
    out.push_back(std::move(m).value());
  }
  return out;
}

}  // namespace sparseface::eval
