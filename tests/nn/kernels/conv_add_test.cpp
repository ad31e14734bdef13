// The convolution with the residual add fused into its epilogue
// (conv_add_u8) against the unfused reference, bit for bit: the scalar
// convolution's bytes, then the scalar add (add_u8 on Isa::scalar) with the
// skip tensor. Every path and dot-product kernel (avx2-madd's madd, ubsw and
// ubsw_s16 by their weights and input codes) over the generated sweep, with
// add parameters drawn per case (shifts from 1 to the largest, ReLU or
// not), the add's inputs either way round, and in place (skip = out).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "nn/kernels/conv.h"
#include "nn/kernels/elementwise.h"
#include "tests/nn/kernels/conv_cases.h"
#include "tests/nn/kernels/conv_run.h"

namespace sparseface {
namespace {

using testing::ConvCase;

struct AddCase {
  AddParams params;
  std::vector<std::uint8_t> skip;
};

AddCase make_add_case(const ConvCase& c, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> log_scale(-3.0, 3.0);
  std::uniform_int_distribution<int> zp(0, 255), byte(0, 255);
  const double a_scale = std::exp2(log_scale(rng)), b_scale = std::exp2(log_scale(rng));
  // Output scales from a quarter of the inputs' to four times; one case in
  // three far below them (multipliers near 2^15 at a small shift).
  const double out_ratio =
      seed % 3 == 1 ? std::exp2(-14.0) : std::exp2(std::uniform_real_distribution<double>(-2.0, 2.0)(rng));
  const double out_scale = std::max(a_scale, b_scale) * out_ratio;
  const bool relu = (rng() % 2) == 0;
  AddCase a;
  a.params = make_add_params(a_scale, zp(rng), b_scale, zp(rng), out_scale, zp(rng), relu).value();
  if (rng() % 4 == 0) a.params.output_max = std::max(a.params.output_min, 127);  // 7-bit activations
  a.skip.resize(c.shape.output_size());
  for (auto& x : a.skip) x = std::uint8_t(byte(rng));
  return a;
}

// conv_add_u8 with guard bytes around out (and skip = out when in_place).
std::vector<std::uint8_t> run_fused(const PackedConv& packed, const ConvCase& c, const AddParams& p,
                                    const std::vector<std::uint8_t>& skip, bool in_place) {
  testing::GuardedBuffers b(c.shape.output_size(), packed.scratch_bytes());
  std::uint8_t* o = b.out_data();
  if (in_place) std::copy(skip.begin(), skip.end(), o);
  conv_add_u8(packed, p, c.input.data(), in_place ? o : skip.data(), o, b.scratch_data());
  return b.take_output();
}

// The unfused reference: scalar convolution, then the scalar add (conv's
// output as input a, or as b when swapped).
std::vector<std::uint8_t> reference(const ConvCase& c, const AddParams& p, const std::vector<std::uint8_t>& skip,
                                    bool swapped) {
  const std::vector<std::uint8_t> conv = testing::run_conv_case(Isa::scalar, c);
  std::vector<std::uint8_t> out(conv.size());
  if (swapped)
    add_u8(Isa::scalar, p, skip.data(), conv.data(), out.data(), out.size());
  else
    add_u8(Isa::scalar, p, conv.data(), skip.data(), out.data(), out.size());
  return out;
}

enum class Variant { w8, w7, w7a7 };

struct Path {
  Isa isa;
  Variant variant;
};

std::string path_name(const ::testing::TestParamInfo<Path>& param) {
  std::string name = to_string(param.param.isa);
  for (char& ch : name)
    if (ch == '-') ch = '_';
  return name + (param.param.variant == Variant::w8 ? "_w8" : param.param.variant == Variant::w7 ? "_w7" : "_w7a7");
}

class ConvAdd : public ::testing::TestWithParam<Path> {};

TEST_P(ConvAdd, FusedEqualsConvThenAddOverSweep) {
  const auto [isa, variant] = GetParam();
  if (!isa_built(isa)) GTEST_SKIP() << to_string(isa) << " is not built into this binary";
  if (!isa_available(isa)) GTEST_SKIP() << "this CPU lacks " << to_string(isa);
  std::uint64_t seed = 5000;
  int cases = 0;
  for (const ConvShape& shape : testing::conv_sweep()) {
    ConvCase c = testing::make_conv_case(shape, seed);
    if (variant != Variant::w8) testing::redraw_weights(c, 63, seed + 1);
    if (variant == Variant::w7a7) {
      c.input_max = 127;
      c.input_zero_point &= 127;
      for (auto& x : c.input) x &= 127;
    }
    const AddCase a = make_add_case(c, seed + 2);
    ++seed;
    SCOPED_TRACE(c.name);
    Result<PackedConv> packed = testing::pack_conv_case(isa, c);
    ASSERT_TRUE(packed.ok()) << packed.error().message;
    if (isa == Isa::avx2_madd && variant == Variant::w7) {
      EXPECT_NE(packed->dot_kernel(), DotKernel::madd);
    }
    // The conv's output as the add's input a, as b (its parameters swapped), and in place.
    const bool swapped = seed % 2 == 0, in_place = seed % 3 == 0;
    const AddParams p = swapped ? swap_add_inputs(a.params) : a.params;
    testing::expect_same_bytes(run_fused(*packed, c, p, a.skip, in_place), reference(c, a.params, a.skip, swapped));
    if (::testing::Test::HasFatalFailure()) return;
    ++cases;
  }
  EXPECT_GT(cases, 100);
}

INSTANTIATE_TEST_SUITE_P(AllPaths, ConvAdd,
                         ::testing::Values(Path{Isa::scalar, Variant::w8}, Path{Isa::avx2_madd, Variant::w8},
                                           Path{Isa::avx2_madd, Variant::w7}, Path{Isa::avx2_madd, Variant::w7a7},
                                           Path{Isa::avx2_vnni, Variant::w8}, Path{Isa::avx512_vnni, Variant::w8},
                                           Path{Isa::avx512_vnni, Variant::w7a7}, Path{Isa::neon_dot, Variant::w8},
                                           Path{Isa::neon_dot, Variant::w7a7}),
                         path_name);

}  // namespace
}  // namespace sparseface
