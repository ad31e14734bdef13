// DRNet as registration methods (pipeline/frame_registration.h): one or two
// network passes, with or without the ICP refinement, on the fp32 or the
// int8 executor (the file's 8-bit weights, or 7-bit ones re-derived at load:
// names ending -int8w7; with 7-bit activations too, -int8w7a7). Each pair prepares its target (the reference's map,
// KD-tree and normals) inside the timed call, as the protocol's "from the
// two sparse clouds in memory" asks; in a burst that work is shared by five
// frames.
#pragma once

#include <memory>

#include "eval/registration_methods.h"
#include "pipeline/nn_inference_network.h"

namespace sparseface::eval {

Result<std::unique_ptr<RegistrationMethod>> make_drnet_method(const MethodContext& context, int passes, bool refine,
                                                              NetworkPrecision precision);

template <int Passes, bool Refine, NetworkPrecision Precision>
Result<std::unique_ptr<RegistrationMethod>> make_drnet_method(const MethodContext& context) {
  return make_drnet_method(context, Passes, Refine, Precision);
}

}  // namespace sparseface::eval
