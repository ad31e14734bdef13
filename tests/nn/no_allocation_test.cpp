// run() allocates nothing: every global operator new in this binary is
// counted (plain and nothrow forms; the kernels' aligned buffers use
// aligned_alloc at load only), and a run between two readings of the
// counter must not move it.
#include <gtest/gtest.h>

#include "nn/int8_network.h"
#include "nn/model_file.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "nn/random_resnet.h"
#include "tests/common/allocation_counter.h"
#include "nn_test_support.h"
#include "torch_fixtures.h"

namespace sparseface::nn {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  const std::size_t before = sparseface::testing::heap_allocations();
  auto* v = new std::vector<int>(100);
  EXPECT_GT(sparseface::testing::heap_allocations(), before);
  delete v;
}

TEST(NoAllocation, Fp32RunAllocatesNothing) {
  const test::TorchFixture& f = test::torch_fixture("drnet");
  Result<Network> net = Network::open(f.model);
  ASSERT_TRUE(net);
  const std::vector<float> input = test::read_floats(f.input);
  ASSERT_TRUE(net->run(input));  // first run outside the count, as start-up
  const std::size_t before = sparseface::testing::heap_allocations();
  for (int i = 0; i < 3; ++i) {
    Result<std::span<const float>> out = net->run(input);
    if (!out) ADD_FAILURE();
  }
  EXPECT_EQ(sparseface::testing::heap_allocations(), before);
}

using test::kWidths;
using test::Width;

// The residual adds fused into their convolutions (fuse_residual_add) on
// the benchmark's ResNet-18 (drnet_half_6x64), every width.
TEST(NoAllocation, Int8FusedResidualAddRunAllocatesNothing) {
  const ResNetSpec spec = benchmark_networks()[0];
  const std::vector<float> input = random_input(resnet18(spec).tensors[0], 21);
  Result<Model> m = quantized_resnet18(spec, input);
  ASSERT_TRUE(m);
  for (Isa isa : available_isas()) {
    for (const auto& [name, weight_bits, activation_bits] : kWidths) {
      Result<Int8Network> net = Int8Network::create(
          *m, isa,
          NetworkOptions{.weight_bits = weight_bits, .activation_bits = activation_bits, .fuse_residual_add = true});
      ASSERT_TRUE(net) << net.error().message;
      EXPECT_EQ(net->fused_adds(), 8u);
      ASSERT_TRUE(net->run(input));
      const std::size_t before = sparseface::testing::heap_allocations();
      for (int i = 0; i < 3; ++i)
        if (!net->run(input)) ADD_FAILURE();
      EXPECT_EQ(sparseface::testing::heap_allocations(), before) << to_string(isa) << " " << name;
    }
  }
}

}  // namespace
}  // namespace sparseface::nn

namespace sparseface::nn {
namespace {

TEST(NoAllocation, Int8RunAllocatesNothing) {
  Result<Model> m = read_model(test::torch_fixture("frnet").model);
  ASSERT_TRUE(m);
  const std::vector<float> input = test::read_floats(test::torch_fixture("frnet").input);
  Result<QuantParams> q = calibrate(*m, input, CalibrationOptions{});
  ASSERT_TRUE(q);
  m->quant = *q;
  for (Isa isa : available_isas()) {
    Result<Int8Network> net = Int8Network::create(*m, isa);
    ASSERT_TRUE(net) << net.error().message;
    ASSERT_TRUE(net->run(input));
    const std::size_t before = sparseface::testing::heap_allocations();
    for (int i = 0; i < 3; ++i)
      if (!net->run(input)) ADD_FAILURE();
    EXPECT_EQ(sparseface::testing::heap_allocations(), before) << to_string(isa);
  }
}

}  // namespace
}  // namespace sparseface::nn
