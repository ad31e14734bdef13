// run() allocates nothing: every global operator new in this binary is
// counted (plain and nothrow forms; the kernels' aligned buffers use
// aligned_alloc at load only), and a run between two readings of the
// counter must not move it.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "nn/int8_network.h"
#include "nn/model_file.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "torch_fixtures.h"

namespace {
std::atomic<std::size_t> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
// The nothrow forms too: whatever they return is freed by the deletes below.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& tag) noexcept { return operator new(n, tag); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace sparseface::nn {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  const std::size_t before = g_allocations.load();
  auto* v = new std::vector<int>(100);
  EXPECT_GT(g_allocations.load(), before);
  delete v;
}

TEST(NoAllocation, Fp32RunAllocatesNothing) {
  const test::TorchFixture& f = test::torch_fixture("drnet");
  Result<Network> net = Network::open(f.model);
  ASSERT_TRUE(net);
  const std::vector<float> input = test::read_floats(f.input);
  ASSERT_TRUE(net->run(input));  // first run outside the count, as start-up
  const std::size_t before = g_allocations.load();
  for (int i = 0; i < 3; ++i) {
    Result<std::span<const float>> out = net->run(input);
    if (!out) ADD_FAILURE();
  }
  EXPECT_EQ(g_allocations.load(), before);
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
    const std::size_t before = g_allocations.load();
    for (int i = 0; i < 3; ++i)
      if (!net->run(input)) ADD_FAILURE();
    EXPECT_EQ(g_allocations.load(), before) << to_string(isa);
  }
}

}  // namespace
}  // namespace sparseface::nn
