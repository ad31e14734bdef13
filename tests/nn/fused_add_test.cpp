// NetworkOptions::fuse_residual_add: the residual adds run in their
// convolutions' output stage (conv_add_u8) with the same bytes as the
// layers run apart, on every available path, for the three benchmark
// networks (nn/random_resnet.h) at 8 bits, with 7-bit weights, and with
// 7-bit weights and activations. That the fused network allocates nothing per
// inference: no_allocation_test.cpp (the allocation counter's binary-wide
// operators live in one file).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "nn/int8_network.h"
#include "nn/random_resnet.h"
#include "nn_test_support.h"

namespace sparseface::nn {
namespace {

using test::kWidths;
using test::Width;

Result<Int8Network> make(const Model& m, Isa isa, const Width& w, bool fuse, bool keep_every_tensor = true) {
  return Int8Network::create(m, isa,
                             NetworkOptions{.keep_every_tensor = keep_every_tensor,
                                            .weight_bits = w.weight_bits,
                                            .activation_bits = w.activation_bits,
                                            .fuse_residual_add = fuse});
}

void expect_fused_equals_unfused(const ResNetSpec& spec) {
  Model base = resnet18(spec, 1);
  const std::vector<float> calibration = random_input(base.tensors[0], 11);
  Result<Model> m = quantized_resnet18(spec, calibration, 8, 1);
  ASSERT_TRUE(m) << m.error().message;
  const std::vector<float> input = random_input(m->tensors[0], 12);
  std::size_t compared = 0;
  for (const Width& w : kWidths) {
    SCOPED_TRACE(spec.name + " " + w.name);
    // The reference: scalar, every layer apart.
    Result<Int8Network> reference = make(*m, Isa::scalar, w, false);
    ASSERT_TRUE(reference) << reference.error().message;
    ASSERT_TRUE(reference->run(input));
    EXPECT_EQ(reference->fused_adds(), 0u);
    for (Isa isa : available_isas()) {
      SCOPED_TRACE(to_string(isa));
      Result<Int8Network> unfused = make(*m, isa, w, false);
      Result<Int8Network> fused = make(*m, isa, w, true);
      ASSERT_TRUE(unfused && fused);
      // ResNet-18: eight blocks, each second convolution's add fused.
      EXPECT_EQ(fused->fused_adds(), 8u);
      ASSERT_TRUE(unfused->run(input));
      ASSERT_TRUE(fused->run(input));
      std::size_t skipped = 0;
      for (std::size_t t = 0; t < m->tensors.size(); ++t) {
        const std::span<const std::uint8_t> r = reference->tensor(t), u = unfused->tensor(t), f = fused->tensor(t);
        ASSERT_TRUE(std::equal(r.begin(), r.end(), u.begin())) << "unfused differs from scalar at tensor " << t;
        if (!fused->tensor_written(t)) {
          ++skipped;
          continue;
        }
        ASSERT_TRUE(std::equal(r.begin(), r.end(), f.begin())) << "fused differs at tensor " << t;
      }
      EXPECT_EQ(skipped, 8u);
      for (std::size_t o = 0; o < m->outputs.size(); ++o) {
        const std::span<const float> a = reference->output(o), b = fused->output(o);
        EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << "output " << o;
      }
      // And with the arena shared as in production (plan_arena's written_at
      // keeps the add's output clear of the convolution's input and the skip).
      Result<Int8Network> shared = make(*m, isa, w, true, /*keep_every_tensor=*/false);
      ASSERT_TRUE(shared);
      ASSERT_TRUE(shared->run(input));
      for (std::size_t o = 0; o < m->outputs.size(); ++o) {
        const std::span<const float> a = reference->output(o), b = shared->output(o);
        EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << "shared arena, output " << o;
      }
      ++compared;
    }
  }
  std::printf("%s: fused = unfused = scalar on %zu path x width pairs\n", spec.name.c_str(), compared);
}

TEST(FusedResidualAdd, SameBytesAsUnfusedOnDrnetHalf) { expect_fused_equals_unfused(benchmark_networks()[0]); }
TEST(FusedResidualAdd, SameBytesAsUnfusedOnResnet18_6x256) { expect_fused_equals_unfused(benchmark_networks()[1]); }
TEST(FusedResidualAdd, SameBytesAsUnfusedOnResnet18_1x256) { expect_fused_equals_unfused(benchmark_networks()[2]); }

}  // namespace
}  // namespace sparseface::nn
