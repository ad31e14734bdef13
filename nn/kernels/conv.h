// int8 2-D convolution, NHWC, batch 1: uint8 activations (per-tensor scale and
// zero point), int8 weights symmetric per output channel (OHWI, [-127, 127]),
// int32 bias, exact int32 accumulation, per-channel requantisation
// (requant.h). A fully connected layer is a 1x1 convolution on a 1 x 1 x C
// input.
//
//   acc[c] = bias[c] + sum over taps and input channels of (q_in - zp_in) * w
//
// Padded taps count as q_in = zp_in (real zero). Every Isa gives the same
// bytes as Isa::scalar.
//
// Use: pack_conv() once per layer at load (it checks the shape, copies and
// reorders the weights for the chosen Isa and allocates); conv_u8() per
// inference (no allocation, no checks, no CPU feature look-ups). conv_u8's
// scratch must hold scratch_bytes() bytes (any alignment) and must not
// overlap in or out; in and out must not overlap.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "common/result.h"
#include "common/aligned_buffer.h"
#include "nn/kernels/elementwise.h"
#include "nn/kernels/isa.h"
#include "nn/kernels/requant.h"

namespace sparseface {

struct ConvShape {
  int in_h = 1, in_w = 1, in_c = 1;
  int out_c = 1;
  int kernel_h = 1, kernel_w = 1;
  int stride_h = 1, stride_w = 1;
  int pad_top = 0, pad_left = 0, pad_bottom = 0, pad_right = 0;
  int dilation_h = 1, dilation_w = 1;

  int out_h() const { return (in_h + pad_top + pad_bottom - dilation_h * (kernel_h - 1) - 1) / stride_h + 1; }
  int out_w() const { return (in_w + pad_left + pad_right - dilation_w * (kernel_w - 1) - 1) / stride_w + 1; }
  std::size_t input_size() const { return std::size_t(in_h) * in_w * in_c; }
  std::size_t output_size() const { return std::size_t(out_h()) * out_w() * out_c; }
  std::size_t weight_count() const { return std::size_t(out_c) * kernel_h * kernel_w * in_c; }
  // Multiply-accumulates of one inference (the benchmarks' unit).
  std::int64_t macs() const { return std::int64_t(out_h()) * out_w() * out_c * kernel_h * kernel_w * in_c; }
};

// Positive sizes, strides and dilations, non-negative padding smaller than the
// dilated kernel, an output of at least 1 x 1, and sizes small enough that
// every index fits an int.
Status check_conv_shape(const ConvShape& shape);

// The dot-product microkernel pack_conv chose for a layer. Only avx2_madd
// has a choice: ubsw_s16 when four products of the largest input code and
// weight fit an s16 (fits_ubsw_s16; 7-bit activations and weights) and the
// layer's taps are whole groups of 8; else ubsw when every weight lies in
// [-kUbswMaxWeight, kUbswMaxWeight] (exact there, and cheaper); madd
// otherwise.
enum class DotKernel : std::uint8_t {
  native,    // the Isa's one dot product (scalar loops, vpdpbusd, sdot)
  madd,      // avx2_madd: two vpmaddwd on s16 pairs, any int8 weights
  ubsw,      // avx2_madd: vpmaddubsw + vpmaddwd(ones), weights in [-64, 64]
  ubsw_s16,  // avx2_madd: two vpmaddubsw added in s16, then vpmaddwd(ones)
};
const char* to_string(DotKernel kernel);

// vpmaddubsw adds two u8 x s8 products into a saturating s16: with
// |w| <= 64 the sum is at most 2 * 255 * 64 = 32640 < 32767 in magnitude,
// so it never saturates. 7-bit quantisation ([-63, 63]) fits.
inline constexpr int kUbswMaxWeight = 64;

// Whether a layer whose largest |w| is max_abs_weight runs on ubsw exactly.
constexpr bool fits_ubsw(int max_abs_weight) { return max_abs_weight <= kUbswMaxWeight; }
// Whether every weight lies in [-kUbswMaxWeight, kUbswMaxWeight].
bool weights_fit_ubsw(std::span<const std::int8_t> weights);

// The largest |w| of the weights (0 for none).
int max_abs_weight(std::span<const std::int8_t> weights);

// Whether two vpmaddubsw pair sums of inputs up to input_max and weights up
// to max_abs_weight in magnitude can be added in s16 without wrapping:
// 4 * input_max * max_abs_weight <= 32767. 7-bit activations (codes up to
// 127) and 7-bit weights (63, or 64) fit: 4 * 127 * 64 = 32512.
constexpr bool fits_ubsw_s16(int input_max, int max_abs_weight) { return 4LL * input_max * max_abs_weight <= 32767; }

class PackedConv;
using ConvKernel = void (*)(const PackedConv&, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch);
using ConvAddKernel = void (*)(const PackedConv&, const AddParams& add, const std::uint8_t* in,
                               const std::uint8_t* skip, std::uint8_t* out, std::byte* scratch);

// One layer's weights in the layout of one Isa's kernel. The fields are the
// kernels' business; the runtime uses isa(), shape() and scratch_bytes(),
// the tests and benchmarks dot_kernel().
class PackedConv {
 public:
  Isa isa() const { return isa_; }
  const ConvShape& shape() const { return shape_; }
  std::size_t scratch_bytes() const { return scratch_bytes_; }
  std::size_t packed_bytes() const { return weights.size(); }
  DotKernel dot_kernel() const { return dot_kernel_; }

  // --- filled by the Isa's packer, read by its kernel ---
  Isa isa_ = Isa::scalar;
  ConvShape shape_;
  std::size_t scratch_bytes_ = 0;
  DotKernel dot_kernel_ = DotKernel::native;
  ConvKernel kernel = nullptr;
  ConvAddKernel kernel_add = nullptr;  // the same with the residual add fused (conv_add_u8)
  std::int32_t input_zero_point = 0;
  std::int32_t input_max = 255;  // the largest input code the caller promised (pack_conv)
  Requant requant;
  AlignedBuffer<std::int8_t> weights;         // Isa-specific order
  AlignedBuffer<std::int32_t> bias;           // per output channel, zero points folded in (Isa-specific)
  AlignedBuffer<std::int32_t> requant_lanes;  // per output channel vectors for SIMD requant (Isa-specific)
  AlignedBuffer<std::uint8_t> zp_row;         // direct and row-tap layouts: tap_bytes of zp_in, a padded tap's input
  AlignedBuffer<std::int32_t>
      tap_corrections;       // direct and row-tap layouts: taps x oc_padded, a padded tap's (zp_in - offset) * sum(w)
  int k_padded = 0;          // reduction length as packed (Isa-specific)
  int taps = 0;              // kernel positions the packed layout loops over
  int tap_bytes = 0;         // packed reduction bytes per tap (a multiple of 4)
  int oc_padded = 0;         // output channels rounded up to the vector width
  int block_vecs = 0;        // vectors of output channels per packed block
  bool im2col = false;       // the kernel gathers patches into scratch first
  bool row_taps = false;     // a tap is a whole kernel row (kernel_w * in_c bytes)
  bool left_shifts = false;  // some channel's multiplier is >= 1
};

// Checks the shape, the weight and bias counts (weights OHWI, values in
// [-127, 127]; bias one per output channel), the zero point ([0,
// input_max]), the requantisation (one entry per output channel) and that
// the exact int32 accumulator cannot overflow; that the Isa is available on
// this CPU; then packs. The spans are copied: the caller may free them
// afterwards. input_max (in [1, 255]) is a promise: no input code the layer
// gets exceeds it (a network with 7-bit activations clamps every tensor to
// [0, 127]); a kernel may rely on it, and a larger code gives unspecified
// bytes.
Result<PackedConv> pack_conv(Isa isa, const ConvShape& shape, std::span<const std::int8_t> weights_ohwi,
                             std::span<const std::int32_t> bias, std::int32_t input_zero_point, const Requant& requant,
                             std::int32_t input_max = 255);

// Runs the packed layer: in is in_h x in_w x in_c, out is out_h x out_w x out_c.
inline void conv_u8(const PackedConv& conv, const std::uint8_t* in, std::uint8_t* out, std::byte* scratch) {
  conv.kernel(conv, in, out, scratch);
}

// The layer with a residual add fused into its output stage: out holds
// add_u8(add, conv_out, skip), byte for byte, where conv_out is what conv_u8
// writes (input a of the add) and skip (input b) is out_h x out_w x out_c;
// the convolution's own output is never written. skip may be out itself
// (the same bytes) but must not overlap it otherwise, nor may either overlap
// in or scratch. For an add whose convolution input is b, swap_add_inputs().
inline void conv_add_u8(const PackedConv& conv, const AddParams& add, const std::uint8_t* in, const std::uint8_t* skip,
                        std::uint8_t* out, std::byte* scratch) {
  conv.kernel_add(conv, add, in, skip, out, scratch);
}

}  // namespace sparseface
