#include "nn/kernels/requant.h"

#include <cmath>
#include <string>

namespace sparseface {

Result<QuantizedMultiplier> quantize_multiplier(double real_multiplier) {
  if (!std::isfinite(real_multiplier) || real_multiplier < 0.0) {
    return Error{ErrorCode::kInvalidArgument,
                 "requantisation multiplier must be finite and non-negative, got " + std::to_string(real_multiplier)};
  }
  if (real_multiplier == 0.0) return QuantizedMultiplier{};
  int exponent = 0;
  const double fraction = std::frexp(real_multiplier, &exponent);  // [0.5, 1)
  std::int64_t q = std::llround(fraction * double(std::int64_t{1} << 31));
  if (q == (std::int64_t{1} << 31)) {  // rounded up to 1.0
    q /= 2;
    ++exponent;
  }
  if (exponent < -31) return QuantizedMultiplier{};  // below 2^-32: every output is zp
  if (exponent > 30) {
    return Error{ErrorCode::kOutOfRange,
                 "requantisation multiplier " + std::to_string(real_multiplier) + " is too large (>= 2^30)"};
  }
  return QuantizedMultiplier{static_cast<std::int32_t>(q), exponent};
}

Result<Requant> make_requant(double input_scale, std::span<const float> weight_scales, double output_scale,
                             std::int32_t output_zero_point, bool relu) {
  if (!(input_scale > 0.0) || !(output_scale > 0.0) || !std::isfinite(input_scale) || !std::isfinite(output_scale)) {
    return Error{ErrorCode::kInvalidArgument, "activation scales must be positive and finite"};
  }
  if (output_zero_point < 0 || output_zero_point > 255) {
    return Error{ErrorCode::kInvalidArgument,
                 "output zero point " + std::to_string(output_zero_point) + " is outside [0, 255]"};
  }
  Requant r;
  r.output_zero_point = output_zero_point;
  r.output_min = relu ? output_zero_point : 0;
  r.output_max = 255;
  r.channels.reserve(weight_scales.size());
  for (std::size_t c = 0; c < weight_scales.size(); ++c) {
    if (!(weight_scales[c] >= 0.0f) || !std::isfinite(weight_scales[c])) {
      return Error{ErrorCode::kInvalidArgument,
                   "weight scale of channel " + std::to_string(c) + " must be finite and non-negative"};
    }
    Result<QuantizedMultiplier> m = quantize_multiplier(input_scale * double(weight_scales[c]) / output_scale);
    if (!m) return Error{m.error().code, "channel " + std::to_string(c) + ": " + m.error().message};
    r.channels.push_back(*m);
  }
  return r;
}

Status check_requant(const Requant& requant, int out_channels) {
  if (out_channels >= 0 && requant.channels.size() != std::size_t(out_channels)) {
    return Error{ErrorCode::kInvalidArgument, "requantisation has " + std::to_string(requant.channels.size()) +
                                                  " channels, the layer has " + std::to_string(out_channels)};
  }
  if (requant.output_zero_point < 0 || requant.output_zero_point > 255 || requant.output_min < 0 ||
      requant.output_max > 255 || requant.output_min > requant.output_max) {
    return Error{ErrorCode::kInvalidArgument,
                 "requantisation output range must lie in [0, 255] with min <= max and zp in [0, 255]"};
  }
  for (std::size_t c = 0; c < requant.channels.size(); ++c) {
    const QuantizedMultiplier m = requant.channels[c];
    const bool zero = m.multiplier == 0 && m.shift == 0;
    const bool q31 = m.multiplier >= (1 << 30) && m.shift >= -31 && m.shift <= 30;
    if (!zero && !q31) {
      return Error{ErrorCode::kInvalidArgument,
                   "channel " + std::to_string(c) +
                       ": multiplier must be Q31 in [2^30, 2^31) with shift in [-31, 30] (use quantize_multiplier)"};
    }
  }
  return ok_status();
}

}  // namespace sparseface
