// Robust kernels for ICP: the weight an estimator gives a correspondence as a
// function of its residual (point distance for point-to-point, distance
// along the target normal for point-to-plane), as iteratively reweighted
// least squares uses them.
//
// A small value type rather than a class hierarchy: the weight is evaluated
// once per correspondence per iteration, and a switch on a plain enum keeps
// that cheap, allocation-free and copyable into options.
#pragma once

#include <cmath>
#include <cstdint>

namespace sparseface {

enum class RobustKernelKind : std::uint8_t {
  kNone,   // least squares: every correspondence weighs 1
  kHuber,  // 1 inside the scale, scale / |r| beyond: outliers count linearly
  kTukey,  // (1 - (r / scale)^2)^2 inside the scale, 0 beyond: outliers do not count
};

struct RobustKernel {
  RobustKernelKind kind = RobustKernelKind::kNone;
  double scale_mm = 1.0;  // where the kernel starts to down-weight; must be > 0

  static RobustKernel none() { return {}; }
  static RobustKernel huber(double scale_mm) { return {RobustKernelKind::kHuber, scale_mm}; }
  static RobustKernel tukey(double scale_mm) { return {RobustKernelKind::kTukey, scale_mm}; }

  double weight(double residual) const {
    const double r = std::abs(residual);
    switch (kind) {
      case RobustKernelKind::kNone: return 1.0;
      case RobustKernelKind::kHuber: return r <= scale_mm ? 1.0 : scale_mm / r;
      case RobustKernelKind::kTukey: {
        if (r >= scale_mm) return 0.0;
        const double u = r / scale_mm;
        return (1.0 - u * u) * (1.0 - u * u);
      }
    }
    return 1.0;
  }
};

const char* to_string(RobustKernelKind kind);

}  // namespace sparseface
