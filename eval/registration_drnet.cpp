#include "eval/registration_drnet.h"

#include <string>

#include "pipeline/frame_registration.h"
#include "pipeline/nn_inference_network.h"

namespace sparseface::eval {
namespace {

class DrnetMethod final : public RegistrationMethod {
 public:
  DrnetMethod(std::string name, FrameRegistration registration)
      : name_(std::move(name)), registration_(std::move(registration)) {}
  std::string_view name() const override { return name_; }
  Result<RigidTransform> register_pair(const SparseFrame& source, const SparseFrame& target) override {
    if (auto s = registration_.set_reference(target); !s.ok()) return s.error();
    auto r = registration_.register_frame(source);
    if (!r) return r.error();
    return r->transform;
  }

 private:
  std::string name_;
  FrameRegistration registration_;
};

}  // namespace

Result<std::unique_ptr<RegistrationMethod>> make_drnet_method(const MethodContext& context, int passes, bool refine,
                                                              NetworkPrecision precision) {
  std::string name = passes == 1 ? "drnet" : "drnet2";
  if (refine) name += "+icp";
  if (precision == NetworkPrecision::kInt8) name += "-int8";
  if (precision == NetworkPrecision::kInt8SevenBit) name += "-int8w7";
  if (precision == NetworkPrecision::kInt8SevenBitActivations) name += "-int8w7a7";
  auto network = open_inference_network(context.drnet_model, precision);
  if (!network)
    return Error{network.error().code, name + ": " + context.drnet_model.string() + ": " + network.error().message +
                                           " (--drnet-model or SPARSEFACE_DRNET_MODEL)"};
  FrameRegistrationOptions options;
  options.drnet.passes = passes;
  options.refine.enabled = refine;
  if (context.refine_iterations) options.refine.icp.criteria.max_iterations = *context.refine_iterations;
  if (context.refine_distance_mm)
    options.refine.icp.criteria.max_correspondence_distance_mm = *context.refine_distance_mm;
  if (context.refine_grid)
    options.refine.icp.search =
        *context.refine_grid ? CorrespondenceSearch::kProjectiveGrid : CorrespondenceSearch::kKdTree;
  auto registration = FrameRegistration::create(std::move(network).value(), options);
  if (!registration) return Error{registration.error().code, name + ": " + registration.error().message};
  return std::unique_ptr<RegistrationMethod>(new DrnetMethod(name, std::move(registration).value()));
}

}  // namespace sparseface::eval
