// The project's ICP (geometry/icp.h) as registration methods, with
// PROTOCOLS.md's baseline settings, and the refinement of another method's
// estimate by a few ICP iterations (a network pass followed by ICP).
#pragma once

#include <cstdint>
#include <memory>

#include "eval/registration_methods.h"
#include "geometry/icp.h"

namespace sparseface::eval {

std::unique_ptr<RegistrationMethod> make_icp_point_method();  // "icp-point"
std::unique_ptr<RegistrationMethod> make_icp_plane_method();  // "icp-plane"

// `first`'s estimate refined by at most `iterations` point-to-plane ICP
// iterations (same reach and stopping rule as the baseline), with
// correspondences from the target's cell grid (geometry/cell_grid.h: a close
// start needs only the neighbouring cells) or the KD-tree; named
// "<first>+icp".
std::unique_ptr<RegistrationMethod> make_icp_refined_method(
    std::unique_ptr<RegistrationMethod> first, std::uint32_t iterations,
    CorrespondenceSearch search = CorrespondenceSearch::kProjectiveGrid);

}  // namespace sparseface::eval
