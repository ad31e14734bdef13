// The protocol's random generator (PROTOCOLS.md, "Random numbers"):
// xoshiro256** seeded with the first four outputs of SplitMix64, uniforms
// from the top 53 bits, Box-Muller normals with nothing cached. Every draw
// that defines a scan goes through this class so that another
// implementation of the protocol draws the same identities and poses.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace sparseface {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

class ProtocolRng {
 public:
  explicit ProtocolRng(std::uint64_t seed) {
    SplitMix64 init(seed);
    for (std::uint64_t& word : s_) word = init.next();
  }

  // xoshiro256** 1.0.
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Box-Muller, two uniforms per normal, the sine branch discarded.
  double normal() {
    const double u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  // floor(n * u): an index in [0, n) as the protocol's shuffles draw it.
  std::uint64_t index(std::uint64_t n) {
    return static_cast<std::uint64_t>(std::floor(static_cast<double>(n) * uniform()));
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

// Purposes of the per-scan generators (PROTOCOLS.md): P = 1 expression,
// P = 2 poses, P = 16 + k the noise and cells of frame k. P = 3 is this
// implementation's: the recognition sets' variation draws (intensity and
// occluder placement jitter), documented in synth/recognition_sets.cpp.
enum class Purpose : std::uint32_t {
  kExpression = 1,
  kPoses = 2,
  kVariation = 3,
  kSensorNoise = 4,
  kFrameBase = 16,
};

// 2^63 + s * 2^24 + j * 2^8 + P.
inline std::uint64_t scan_seed(std::uint64_t identity_seed, std::uint32_t scan, std::uint32_t purpose) {
  return (1ULL << 63) + (identity_seed << 24) + (static_cast<std::uint64_t>(scan) << 8) + purpose;
}
inline std::uint64_t frame_seed(std::uint64_t identity_seed, std::uint32_t scan, std::uint32_t frame) {
  return scan_seed(identity_seed, scan, static_cast<std::uint32_t>(Purpose::kFrameBase) + frame);
}

}  // namespace sparseface
