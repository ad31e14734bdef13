#include "eval/registration_icp.h"

#include <string>

#include "geometry/icp.h"

namespace sparseface::eval {
namespace {

class IcpMethod final : public RegistrationMethod {
 public:
  IcpMethod(std::string name, std::unique_ptr<TransformationEstimator> estimator, IcpOptions options)
      : name_(std::move(name)), estimator_(std::move(estimator)), options_(options) {}

  std::string_view name() const override { return name_; }

  Result<RigidTransform> register_pair(const SparseFrame& source, const SparseFrame& target) override {
    if (Status s = target_.prepare(target, estimator_->needs_target_normals()); !s) return s.error();
    auto r = aligner_.align(source, target_, *estimator_, options_);
    if (!r) return r.error();
    return r->transform;
  }

 private:
  std::string name_;
  std::unique_ptr<TransformationEstimator> estimator_;
  IcpOptions options_;
  IcpTarget target_;
  IcpAligner aligner_;
};

class RefinedMethod final : public RegistrationMethod {
 public:
  RefinedMethod(std::unique_ptr<RegistrationMethod> first, std::uint32_t iterations, CorrespondenceSearch search)
      : first_(std::move(first)), name_(std::string(first_->name()) + "+icp") {
    options_.criteria.max_iterations = iterations;
    options_.search = search;
  }

  std::string_view name() const override { return name_; }

  Result<RigidTransform> register_pair(const SparseFrame& source, const SparseFrame& target) override {
    auto initial = first_->register_pair(source, target);
    if (!initial) return initial.error();
    if (Status s = target_.prepare(target, true); !s) return s.error();
    auto r = aligner_.align(source, target_, estimator_, options_, *initial);
    if (!r) return r.error();
    return r->transform;
  }

 private:
  std::unique_ptr<RegistrationMethod> first_;
  std::string name_;
  PointToPlaneEstimator estimator_;
  IcpOptions options_;
  IcpTarget target_;
  IcpAligner aligner_;
};

}  // namespace

std::unique_ptr<RegistrationMethod> make_icp_point_method() {
  return std::make_unique<IcpMethod>("icp-point", std::make_unique<PointToPointEstimator>(), IcpOptions{});
}

std::unique_ptr<RegistrationMethod> make_icp_plane_method() {
  return std::make_unique<IcpMethod>("icp-plane", std::make_unique<PointToPlaneEstimator>(), IcpOptions{});
}

std::unique_ptr<RegistrationMethod> make_icp_refined_method(std::unique_ptr<RegistrationMethod> first,
                                                            std::uint32_t iterations, CorrespondenceSearch search) {
  return std::make_unique<RefinedMethod>(std::move(first), iterations, search);
}

}  // namespace sparseface::eval
