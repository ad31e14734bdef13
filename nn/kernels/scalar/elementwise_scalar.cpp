// Reference residual add, max pooling and global average pooling.
#include <algorithm>
#include <cstring>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {

__extension__ typedef __int128 Int128;

std::uint8_t add_u8_value(const AddParams& p, std::uint8_t a, std::uint8_t b) {
  // >> of a negative int32 is an arithmetic shift (C++20): the floor.
  const std::int32_t v = (std::int32_t(a) * p.a_multiplier + std::int32_t(b) * p.b_multiplier + p.offset) >> p.shift;
  return static_cast<std::uint8_t>(std::clamp(v, p.output_min, p.output_max));
}

void add_u8_scalar(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                   std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) out[i] = add_u8_value(p, a[i], b[i]);
}

void quantize_u8_scalar(float inverse_scale, float zero_point, const float* in, std::uint8_t* out, std::size_t count,
                        std::uint8_t max_code) {
  for (std::size_t i = 0; i < count; ++i) out[i] = quantize_u8_value(in[i], inverse_scale, zero_point, max_code);
}

namespace {
// The channel count a constant for the usual ones, locals throughout: a byte
// store may alias anything, so a count read through a pointer would be
// reloaded after every store.
template <std::size_t C>
void interleave_fixed(const std::uint8_t* planar, std::size_t pixels, std::uint8_t* hwc) {
  for (std::size_t p = 0; p < pixels; ++p)
    for (std::size_t c = 0; c < C; ++c) hwc[p * C + c] = planar[c * pixels + p];
}
}  // namespace

void interleave_u8_scalar(const std::uint8_t* planar, std::size_t pixels, std::size_t channels, std::uint8_t* hwc) {
  switch (channels) {
    case 1:
      if (pixels > 0) std::memcpy(hwc, planar, pixels);  // memcpy takes no null pointer, even for 0 bytes
      return;
    case 2: interleave_fixed<2>(planar, pixels, hwc); return;
    case 3: interleave_fixed<3>(planar, pixels, hwc); return;
    case 4: interleave_fixed<4>(planar, pixels, hwc); return;
    case 6: interleave_fixed<6>(planar, pixels, hwc); return;
    default:
      for (std::size_t p = 0; p < pixels; ++p)
        for (std::size_t c = 0; c < channels; ++c) hwc[p * channels + c] = planar[c * pixels + p];
  }
}

void maxpool_u8_scalar(const PoolShape& s, const std::uint8_t* in, std::uint8_t* out) {
  const std::size_t c = static_cast<std::size_t>(s.channels), row_stride = static_cast<std::size_t>(s.in_w) * c;
  for_each_pool_window(s, in, out, [&](std::uint8_t* o, const std::uint8_t* first, int rows, int cols) {
    std::fill(o, o + c, std::uint8_t{0});
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < cols; ++k) {
        const std::uint8_t* x = first + static_cast<std::size_t>(r) * row_stride + static_cast<std::size_t>(k) * c;
        for (std::size_t ch = 0; ch < c; ++ch) o[ch] = std::max(o[ch], x[ch]);
      }
    }
  });
}

void global_avgpool_u8_scalar(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out) {
  // Channel by channel over a strided column keeps the run allocation-free
  // without a caller-provided accumulator row.
  for (int ch = 0; ch < p.channels; ++ch) {
    std::int32_t sum = 0;
    const std::uint8_t* x = in + ch;
    for (int i = 0; i < p.pixels; ++i) sum += x[std::size_t(i) * p.channels];
    const std::int32_t acc = sum - p.input_zero_point * p.pixels;
    // acc * M0 / (pixels * 2^(31 - shift)), rounded once: |acc| < 2^31, so the
    // numerator needs 62 bits and the denominator up to 85.
    const Int128 num = Int128(acc) * p.multiplier.multiplier;
    const Int128 den = Int128(p.pixels) << (31 - p.multiplier.shift);
    const Int128 mag = ((num < 0 ? -num : num) + den / 2) / den;
    std::int64_t v = p.output_zero_point + std::int64_t(num < 0 ? -mag : mag);
    v = std::clamp<std::int64_t>(v, p.output_min, p.output_max);
    out[ch] = std::uint8_t(v);
  }
}

}  // namespace sparseface
