// Every available SIMD path against the scalar reference, bit for bit, over
// the generated sweep. Paths this CPU lacks are skipped (GTEST_SKIP), never
// passed silently.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "nn/kernels/conv.h"
#include "tests/nn/kernels/conv_cases.h"
#include "tests/nn/kernels/conv_run.h"

namespace sparseface {
namespace {

using testing::ConvCase;

std::vector<std::uint8_t> run(Isa isa, const ConvCase& c) { return testing::run_conv_case(isa, c); }

class ConvIsa : public ::testing::TestWithParam<Isa> {};

TEST_P(ConvIsa, BitExactAgainstScalarOverSweep) {
  const Isa isa = GetParam();
  if (!isa_built(isa)) GTEST_SKIP() << to_string(isa) << " is not built into this binary";
  if (!isa_available(isa)) GTEST_SKIP() << "this CPU lacks " << to_string(isa);
  std::uint64_t seed = 1000;
  for (const ConvShape& shape : testing::conv_sweep()) {
    const ConvCase c = testing::make_conv_case(shape, seed++);
    SCOPED_TRACE(c.name);
    testing::expect_same_bytes(run(isa, c), run(Isa::scalar, c));
    if (::testing::Test::HasFatalFailure()) return;
  }
}

// Larger layers of the networks' kinds: several tiles and blocks, and a
// second run on the same packed layer gives the same bytes (no state).
TEST_P(ConvIsa, BitExactOnNetworkLayers) {
  const Isa isa = GetParam();
  if (!isa_built(isa)) GTEST_SKIP() << to_string(isa) << " is not built into this binary";
  if (!isa_available(isa)) GTEST_SKIP() << "this CPU lacks " << to_string(isa);
  const ConvShape shapes[] = {
      testing::conv_shape(24, 24, 6, 64, 7, 2, 3),  // DRNet stem at 48 x 48
      testing::conv_shape(24, 24, 1, 64, 7, 2, 3),  // FRNet stem
      testing::conv_shape(96, 96, 6, 64, 7, 2, 3),  // the shipped DRNet's stem
      testing::conv_shape(96, 96, 1, 64, 7, 2, 3),   testing::conv_shape(12, 12, 64, 64, 3, 1, 1),
      testing::conv_shape(12, 12, 64, 128, 3, 2, 1), testing::conv_shape(12, 12, 64, 128, 1, 2, 0),  // downsample
      testing::conv_shape(3, 3, 512, 512, 3, 1, 1),
  };
  std::uint64_t seed = 77;
  for (const ConvShape& shape : shapes) {
    const ConvCase c = testing::make_conv_case(shape, seed++);
    SCOPED_TRACE(c.name);
    const auto expected = run(Isa::scalar, c);
    EXPECT_EQ(run(isa, c), expected);
    EXPECT_EQ(run(isa, c), expected);
  }
}

// The largest products and pair sums: inputs 255 against weights +-127 (and
// the zero point 0, so that they all count), scaled so that the exact
// accumulators land mid-range. A path whose 16-bit pair sums saturated
// (vpmaddubsw: 2 * 255 * 127 > 32767) would give about half of them.
TEST_P(ConvIsa, BitExactAtTheExtremes) {
  const Isa isa = GetParam();
  if (!isa_built(isa)) GTEST_SKIP() << to_string(isa) << " is not built into this binary";
  if (!isa_available(isa)) GTEST_SKIP() << "this CPU lacks " << to_string(isa);
  const ConvShape shapes[] = {
      testing::conv_shape(6, 6, 32, 24, 3, 1, 0),  // direct: a two-ymm block and a one-ymm block
      testing::conv_shape(9, 9, 6, 16, 7, 2, 0),   // im2col (the stem's channel count)
  };
  std::uint64_t seed = 300;
  for (const ConvShape& shape : shapes) {
    ConvCase c = testing::make_conv_case(shape, seed++);
    SCOPED_TRACE(c.name);
    const int per_channel = shape.kernel_h * shape.kernel_w * shape.in_c;
    for (auto& x : c.input) x = 255;
    c.input_zero_point = 0;
    for (std::size_t i = 0; i < c.weights.size(); ++i) {
      const int oc = int(i) / per_channel;
      c.weights[i] = oc % 3 == 2 ? std::int8_t(i % 2 ? 127 : -127) : std::int8_t(oc % 3 ? -127 : 127);
    }
    for (auto& b : c.bias) b = 0;
    c.requant.output_zero_point = 128;
    c.requant.output_min = 0;
    c.requant.output_max = 255;
    for (auto& q : c.requant.channels) q = quantize_multiplier(100.0 / (255.0 * 127.0 * per_channel)).value();
    const auto expected = run(Isa::scalar, c);
    EXPECT_EQ(expected.front(), 228);  // the all-+127 channel: 128 + 100
    EXPECT_EQ(run(isa, c), expected);
  }
}

// The runtime's route: SPARSEFACE_NN_ISA forces each path in turn, and the
// path it yields gives the reference's bytes.
TEST(ConvDispatch, EachForcedPathEqualsScalar) {
  const char* old = std::getenv("SPARSEFACE_NN_ISA");
  const std::string saved = old ? old : "";
  const ConvCase c = testing::make_conv_case(testing::conv_shape(11, 9, 24, 40, 3, 2, 1), 5);
  const auto expected = run(Isa::scalar, c);
  for (Isa isa : available_isas()) {
    setenv("SPARSEFACE_NN_ISA", to_string(isa), 1);
    auto chosen = isa_from_environment();
    ASSERT_TRUE(chosen.ok()) << chosen.error().message;
    ASSERT_EQ(*chosen, isa);
    EXPECT_EQ(run(*chosen, c), expected) << to_string(isa);
  }
  if (old)
    setenv("SPARSEFACE_NN_ISA", saved.c_str(), 1);
  else
    unsetenv("SPARSEFACE_NN_ISA");
}

// Packing for a path this CPU or build lacks is an error, not a fallback.
TEST(ConvDispatch, PackingForAnUnavailablePathIsAnError) {
  const ConvCase c = testing::make_conv_case(testing::conv_shape(5, 5, 8, 8, 3, 1, 1), 6);
  for (Isa isa : {Isa::avx2_madd, Isa::avx2_vnni, Isa::avx512_vnni, Isa::neon_dot}) {
    if (isa_available(isa)) continue;
    auto packed = pack_conv(isa, c.shape, c.weights, c.bias, c.input_zero_point, c.requant);
    EXPECT_FALSE(packed.ok()) << to_string(isa);
  }
}

// Test names take letters, digits and '_' only: "avx2-madd" becomes avx2_madd.
std::string test_name(const ::testing::TestParamInfo<Isa>& param) {
  std::string name = to_string(param.param);
  for (char& ch : name)
    if (ch == '-') ch = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(AllPaths, ConvIsa,
                         ::testing::Values(Isa::avx2_madd, Isa::avx2_vnni, Isa::avx512_vnni, Isa::neon_dot), test_name);

}  // namespace
}  // namespace sparseface
