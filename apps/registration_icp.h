// The project's ICP (geometry/icp.h) as registration methods, with
// PROTOCOLS.md's baseline settings, and the refinement of another method's
// estimate by a few ICP iterations (a network pass followed by ICP).
#pragma once

#include <cstdint>
#include <memory>

#include "apps/registration_methods.h"

namespace sparseface::apps {

std::unique_ptr<RegistrationMethod> make_icp_point_method();  // "icp-point"
std::unique_ptr<RegistrationMethod> make_icp_plane_method();  // "icp-plane"

// `first`'s estimate refined by at most `iterations` point-to-plane ICP
// iterations (same reach and stopping rule as the baseline); named
// "<first>+icp".
std::unique_ptr<RegistrationMethod> make_icp_refined_method(std::unique_ptr<RegistrationMethod> first,
                                                            std::uint32_t iterations);

}  // namespace sparseface::apps
