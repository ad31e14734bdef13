// Open3D's ICP (baselines/open3d) as registration methods, when built.
#pragma once

#include <memory>

#include "eval/registration_methods.h"

namespace sparseface::eval {

std::unique_ptr<RegistrationMethod> make_open3d_point_method();  // "open3d-point"
std::unique_ptr<RegistrationMethod> make_open3d_plane_method();  // "open3d-plane"

}  // namespace sparseface::eval
