#include "eval/registration_open3d.h"

#include <vector>

#include "baselines/open3d/open3d_icp.h"
#include "geometry/frame_points.h"

namespace sparseface::eval {
namespace {

class Open3dMethod final : public RegistrationMethod {
 public:
  Open3dMethod(std::string_view name, Open3dIcpMethod method) : name_(name), method_(method) {}

  std::string_view name() const override { return name_; }

  Result<RigidTransform> register_pair(const SparseFrame& source, const SparseFrame& target) override {
    for (const SparseFrame* f : {&source, &target}) {
      if (const FrameCheck c = check(*f); c != FrameCheck::kOk) {
        return Error{ErrorCode::kInvalidArgument, std::string("frame rejected: ") + to_string(c)};
      }
    }
    frame_points(source, source_);
    frame_points(target, target_);
    auto r = open3d_icp(source_, target_, method_);
    if (!r) return r.error();
    return r->transform;
  }

 private:
  std::string_view name_;
  Open3dIcpMethod method_;
  std::vector<Eigen::Vector3f> source_, target_;
};

}  // namespace

std::unique_ptr<RegistrationMethod> make_open3d_point_method() {
  return std::make_unique<Open3dMethod>("open3d-point", Open3dIcpMethod::kPointToPoint);
}

std::unique_ptr<RegistrationMethod> make_open3d_plane_method() {
  return std::make_unique<Open3dMethod>("open3d-plane", Open3dIcpMethod::kPointToPlane);
}

}  // namespace sparseface::eval
