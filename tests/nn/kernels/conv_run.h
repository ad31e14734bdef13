// Runs one generated convolution case on one path, with guard bytes around
// the output and the scratch that catch writes outside them (a GoogleTest
// failure). An empty result when packing fails (also a failure).
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <vector>

#include "nn/kernels/conv.h"
#include "tests/nn/kernels/conv_cases.h"

namespace sparseface {

// GoogleTest prints the enum by name in failures.
inline void PrintTo(DotKernel kernel, std::ostream* os) { *os << to_string(kernel); }

}  // namespace sparseface

namespace sparseface::testing {

// An output and a scratch buffer with guard bytes on both sides of each, so
// that a kernel writing past either fails take_output().
struct GuardedBuffers {
  static constexpr std::size_t kGuard = 64;
  std::vector<std::uint8_t> out;
  std::vector<std::byte> scratch;

  GuardedBuffers(std::size_t out_bytes, std::size_t scratch_bytes)
      : out(out_bytes + 2 * kGuard, 0xC3), scratch(scratch_bytes + 2 * kGuard, std::byte{0x3C}) {}
  std::uint8_t* out_data() { return out.data() + kGuard; }
  std::byte* scratch_data() { return scratch.data() + kGuard; }
  // Checks the guards and returns the output between them.
  std::vector<std::uint8_t> take_output() const {
    for (std::size_t i = 0; i < kGuard; ++i) {
      EXPECT_EQ(out[i], 0xC3);
      EXPECT_EQ(out[out.size() - 1 - i], 0xC3);
      EXPECT_EQ(scratch[i], std::byte{0x3C});
      EXPECT_EQ(scratch[scratch.size() - 1 - i], std::byte{0x3C});
    }
    return {out.begin() + kGuard, out.end() - kGuard};
  }
};

inline std::vector<std::uint8_t> run_conv_case(const PackedConv& packed, const ConvCase& c) {
  GuardedBuffers b(c.shape.output_size(), packed.scratch_bytes());
  conv_u8(packed, c.input.data(), b.out_data(), b.scratch_data());
  return b.take_output();
}

inline std::vector<std::uint8_t> run_conv_case(Isa isa, const ConvCase& c) {
  auto packed = pack_conv(isa, c.shape, c.weights, c.bias, c.input_zero_point, c.requant, c.input_max);
  EXPECT_TRUE(packed.ok()) << (packed.ok() ? "" : packed.error().message);
  if (!packed.ok()) return {};
  return run_conv_case(*packed, c);
}

// The case packed for one path; packing must succeed (a failure otherwise,
// and the test stops).
inline Result<PackedConv> pack_conv_case(Isa isa, const ConvCase& c) {
  return pack_conv(isa, c.shape, c.weights, c.bias, c.input_zero_point, c.requant, c.input_max);
}

// The same bytes, or a failure naming the first that differs.
inline void expect_same_bytes(const std::vector<std::uint8_t>& got, const std::vector<std::uint8_t>& expected) {
  ASSERT_EQ(got.size(), expected.size());
  std::size_t first = 0;
  while (first < got.size() && got[first] == expected[first]) ++first;
  ASSERT_EQ(first, got.size()) << "first difference at " << first << ": " << int(got[first]) << " vs "
                               << int(expected[first]);
}

// The packed layer's bytes against the scalar reference's.
inline void expect_equals_scalar(const PackedConv& packed, const ConvCase& c) {
  expect_same_bytes(run_conv_case(packed, c), run_conv_case(Isa::scalar, c));
}

}  // namespace sparseface::testing
