// The run functions allocate nothing (iceoryx habit: no heap after start-up):
// a counting global operator new in this test binary sees zero allocations
// while conv_u8, add_u8, maxpool_u8 and global_avgpool_u8 run on every path.
#include <gtest/gtest.h>

#include <vector>

#include "nn/kernels/conv.h"
#include "nn/kernels/elementwise.h"
#include "tests/common/allocation_counter.h"
#include "tests/nn/kernels/conv_cases.h"

namespace sparseface {
namespace {

TEST(NoAllocation, RunFunctionsAllocateNothing) {
  const ConvShape shapes[] = {testing::conv_shape(13, 11, 6, 64, 7, 2, 3), testing::conv_shape(9, 9, 32, 48, 3, 1, 1),
                              testing::conv_shape(9, 9, 5, 17, 3, 1, 1, 2), testing::conv_shape(8, 8, 16, 24, 1, 2, 0)};
  PoolShape pool;
  pool.in_h = pool.in_w = 9;
  pool.channels = 32;
  pool.kernel_h = pool.kernel_w = 3;
  pool.stride_h = pool.stride_w = 2;
  pool.pad_top = pool.pad_left = pool.pad_bottom = pool.pad_right = 1;
  const AddParams add = make_add_params(0.05, 3, 0.02, 200, 0.04, 10, true).value();
  const AvgPoolParams avg = make_global_avgpool_params(81, 32, 0.05, 3, 0.01, 7).value();
  std::vector<std::uint8_t> a(81 * 32, 7), b(81 * 32, 9), out(81 * 32);
  for (Isa isa : available_isas()) {
    for (const ConvShape& shape : shapes) {
      const testing::ConvCase c = testing::make_conv_case(shape, 3);
      auto packed = pack_conv(isa, c.shape, c.weights, c.bias, c.input_zero_point, c.requant);
      ASSERT_TRUE(packed.ok());
      std::vector<std::uint8_t> conv_out(shape.output_size());
      std::vector<std::byte> scratch(packed->scratch_bytes());
      const std::size_t before = testing::heap_allocations();
      conv_u8(*packed, c.input.data(), conv_out.data(), scratch.data());
      EXPECT_EQ(testing::heap_allocations(), before) << to_string(isa) << " conv " << c.name;
    }
    const std::size_t before = testing::heap_allocations();
    add_u8(isa, add, a.data(), b.data(), out.data(), a.size());
    maxpool_u8(isa, pool, a.data(), out.data());
    global_avgpool_u8(isa, avg, a.data(), out.data());
    EXPECT_EQ(testing::heap_allocations(), before) << to_string(isa) << " add/pool";
  }
  // The counter works: packing does allocate.
  const std::size_t before = testing::heap_allocations();
  const testing::ConvCase c = testing::make_conv_case(shapes[1], 4);
  auto packed = pack_conv(Isa::scalar, c.shape, c.weights, c.bias, c.input_zero_point, c.requant);
  EXPECT_GT(testing::heap_allocations(), before);
}

}  // namespace
}  // namespace sparseface
