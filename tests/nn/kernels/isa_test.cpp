// Run-time dispatch: names, the CPU's paths, and the SPARSEFACE_NN_ISA
// override (an unavailable path is an error, not a fallback).
#include "nn/kernels/isa.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace sparseface {
namespace {

class IsaEnvironment : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* old = std::getenv("SPARSEFACE_NN_ISA");
    had_ = old != nullptr;
    if (had_) old_ = old;
  }
  void TearDown() override {
    if (had_)
      setenv("SPARSEFACE_NN_ISA", old_.c_str(), 1);
    else
      unsetenv("SPARSEFACE_NN_ISA");
  }
  bool had_ = false;
  std::string old_;
};

TEST(Isa, NamesRoundTrip) {
  for (Isa isa : {Isa::scalar, Isa::avx2_madd, Isa::avx2_vnni, Isa::avx512_vnni, Isa::neon_dot}) {
    auto parsed = parse_isa(to_string(isa));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, isa);
  }
  EXPECT_FALSE(parse_isa("sse2").ok());
  EXPECT_FALSE(parse_isa("").ok());
}

TEST(Isa, ScalarIsAlwaysAvailableAndDetectPicksTheLast) {
  ASSERT_FALSE(available_isas().empty());
  EXPECT_EQ(available_isas().front(), Isa::scalar);
  EXPECT_EQ(detect_isa(), available_isas().back());
  EXPECT_TRUE(isa_available(Isa::scalar));
  for (Isa isa : available_isas()) EXPECT_TRUE(isa_built(isa));
#if defined(__x86_64__)
  EXPECT_FALSE(isa_available(Isa::neon_dot));
  // What this CPU reports, cross-checked with GCC's own detection.
  EXPECT_EQ(isa_available(Isa::avx2_madd),
            isa_built(Isa::avx2_madd) && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
  // The AVX2-only path ranks below the dot-product ones: detect_isa() takes
  // avx2-madd only where neither VNNI path runs.
  if (isa_available(Isa::avx2_vnni) || isa_available(Isa::avx512_vnni)) {
    EXPECT_NE(detect_isa(), Isa::avx2_madd);
  } else if (isa_available(Isa::avx2_madd)) {
    EXPECT_EQ(detect_isa(), Isa::avx2_madd);
  }
  EXPECT_EQ(isa_available(Isa::avx512_vnni), isa_built(Isa::avx512_vnni) && __builtin_cpu_supports("avx512vnni") &&
                                                 __builtin_cpu_supports("avx512bw") &&
                                                 __builtin_cpu_supports("avx512vl"));
#elif defined(__aarch64__)
  EXPECT_FALSE(isa_available(Isa::avx512_vnni));
  EXPECT_FALSE(isa_available(Isa::avx2_vnni));
  EXPECT_FALSE(isa_available(Isa::avx2_madd));
#endif
}

TEST_F(IsaEnvironment, OverrideForcesEachAvailablePath) {
  unsetenv("SPARSEFACE_NN_ISA");
  EXPECT_EQ(isa_from_environment().value(), detect_isa());
  for (Isa isa : available_isas()) {
    setenv("SPARSEFACE_NN_ISA", to_string(isa), 1);
    auto chosen = isa_from_environment();
    ASSERT_TRUE(chosen.ok()) << chosen.error().message;
    EXPECT_EQ(*chosen, isa);
  }
}

TEST_F(IsaEnvironment, OverrideToAnUnavailableOrUnknownPathIsAnError) {
  for (Isa isa : {Isa::avx2_madd, Isa::avx2_vnni, Isa::avx512_vnni, Isa::neon_dot}) {
    if (isa_available(isa)) continue;
    setenv("SPARSEFACE_NN_ISA", to_string(isa), 1);
    auto chosen = isa_from_environment();
    ASSERT_FALSE(chosen.ok());
    EXPECT_NE(chosen.error().message.find("not available"), std::string::npos);
  }
  setenv("SPARSEFACE_NN_ISA", "avx1024", 1);
  auto chosen = isa_from_environment();
  ASSERT_FALSE(chosen.ok());
  EXPECT_NE(chosen.error().message.find("unknown"), std::string::npos);
}

}  // namespace
}  // namespace sparseface
