// DRNet as registration methods (pipeline/frame_registration.h): one or two
// network passes, with or without the ICP refinement, on the fp32 or the
// int8 executor. Each pair prepares its target (the reference's map,
// KD-tree and normals) inside the timed call, as the protocol's "from the
// two sparse clouds in memory" asks; in a burst that work is shared by five
// frames.
#pragma once

#include <memory>

#include "apps/registration_methods.h"

namespace sparseface::apps {

Result<std::unique_ptr<RegistrationMethod>> make_drnet_method(const MethodContext& context, int passes, bool refine,
                                                              bool int8);

template <int Passes, bool Refine, bool Int8>
Result<std::unique_ptr<RegistrationMethod>> make_drnet_method(const MethodContext& context) {
  return make_drnet_method(context, Passes, Refine, Int8);
}

}  // namespace sparseface::apps
