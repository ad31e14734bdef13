// The protocol's test vectors (PROTOCOLS.md, "Random numbers").
#include <gtest/gtest.h>

#include "synth/face.h"
#include "common/random.h"

namespace sparseface {
namespace {

TEST(ProtocolRng, GeneratorTestVector) {
  ProtocolRng rng(1);
  EXPECT_EQ(rng.next(), 0xb3f2af6d0fc710c5ULL);
  EXPECT_EQ(rng.next(), 0x853b559647364ceaULL);
  EXPECT_EQ(rng.next(), 0x92f89756082a4514ULL);
}

TEST(ProtocolRng, IdentityWeightsTestVector) {
  const std::vector<double> w = identity_weights(1'000'000);
  ASSERT_EQ(w.size(), 100u);
  EXPECT_NEAR(w[0], 2.051093847063896, 1e-12);
  EXPECT_NEAR(w[1], -0.752540949247599, 1e-12);
  EXPECT_NEAR(w[2], -0.599049115936198, 1e-12);
}

TEST(ProtocolRng, DifficultPairPoseUniformsTestVector) {
  const std::uint64_t seed = scan_seed(1'010'000, 0, static_cast<std::uint32_t>(Purpose::kPoses));
  EXPECT_EQ(seed, 0x80000f6950000002ULL);
  ProtocolRng rng(seed);
  EXPECT_NEAR(rng.uniform(), 0.655174553333603, 1e-15);
  EXPECT_NEAR(rng.uniform(), 0.383469467256758, 1e-15);
  EXPECT_NEAR(rng.uniform(), 0.894062668288429, 1e-15);
}

TEST(ProtocolRng, UniformsAreInUnitIntervalAndNormalsHaveUnitVariance) {
  ProtocolRng rng(42);
  double sum = 0, sum2 = 0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double z = rng.normal();
    sum += z;
    sum2 += z * z;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.01);
  EXPECT_NEAR(sum2 / kN, 1.0, 0.01);
}

}  // namespace
}  // namespace sparseface
