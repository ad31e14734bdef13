// Shared by the io tests: a scratch directory per test, whole-file byte
// access, and records with known contents plus field-by-field comparisons.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/file_bytes.h"
#include "common/scratch_dir.h"
#include "frames/ir_frame.h"
#include "io/records.h"

namespace sparseface::test {

inline std::filesystem::path scratch_dir() { return sparseface::testing::scratch_dir("io"); }

// Flips every bit of a dataset file's 20-byte header in turn and reads the
// result with `read_damaged`: the version field (bytes 8..11) must give
// kVersion, every other byte kCorrupt (FORMAT.md's header, shared by every kind).
template <typename ReadDamaged>
void expect_flipped_header_bits_rejected(const std::vector<std::uint8_t>& whole, ReadDamaged read_damaged) {
  constexpr std::size_t kFileHeaderBytes = 20;
  for (std::size_t at = 0; at < kFileHeaderBytes; ++at) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<std::uint8_t> bytes = whole;
      bytes[at] ^= static_cast<std::uint8_t>(1u << bit);
      const Status s = read_damaged(bytes);
      ASSERT_FALSE(s) << "byte " << at << " bit " << bit;
      const ErrorCode expected = at >= 8 && at < 12 ? ErrorCode::kVersion : ErrorCode::kCorrupt;
      ASSERT_EQ(s.error().code, expected) << "byte " << at << " bit " << bit << ": " << s.error().message;
    }
  }
}

using sparseface::testing::read_bytes;
using sparseface::testing::write_bytes;

// A sealed frame whose every field depends on `seed`, with `count` points.
inline SparseFrame make_frame(std::uint32_t seed, std::uint32_t count) {
  SparseFrame frame{};
  frame.count = count;
  frame.sequence_number = 1000u + seed;
  frame.capture_time_ns = -5'000'000'000LL + static_cast<std::int64_t>(seed) * 33'333'333LL;
  frame.sensor_id = 7u + seed;
  frame.frame_flags = seed % 3;
  for (std::uint32_t i = 0; i < count; ++i) {
    const float f = static_cast<float>(i) + 0.25f * static_cast<float>(seed);
    frame.xyz[i][0] = -40.0f + 0.125f * f;
    frame.xyz[i][1] = 30.0f - 0.0625f * f;
    frame.xyz[i][2] = 300.0f + std::sin(f);
    frame.point_flags[i] = static_cast<std::uint8_t>((i + seed) % 4);
    frame.confidence[i] = static_cast<std::uint8_t>((i * 37 + seed) % 256);
  }
  seal(frame);
  return frame;
}

// A valid IR frame of random pixels below 2^bits, every field from `seed`.
// On the heap (the struct is about 2 MB) and value-initialised, so the
// unused capacity is zero, as the reader leaves it.
inline std::unique_ptr<IrFrame> make_ir_frame(std::uint32_t seed, std::uint32_t width, std::uint32_t height,
                                              std::uint32_t bits) {
  auto frame = std::make_unique<IrFrame>();
  frame->width = width;
  frame->height = height;
  frame->bits_per_pixel = bits;
  frame->sequence_number = 0xFEDC000000000000ull + seed;
  frame->capture_time_ns = -7'000'000'000LL + static_cast<std::int64_t>(seed) * 16'666'667LL;
  frame->sensor_id = 0xA0000000u + seed;
  frame->valid = 1;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::uint32_t> value(0, (1u << bits) - 1);
  for (std::size_t i = 0; i < std::size_t{width} * height; ++i) {
    frame->pixels[i] = static_cast<std::uint16_t>(value(rng));
  }
  return frame;
}

inline HeadPose make_pose(double seed) {
  HeadPose pose;
  pose.euler = {1.5 * seed, -2.25 * seed, 0.1 + seed};
  pose.translation = {0.5 * seed, -1.0 / 3.0 * seed, 10.0 + seed};
  return pose;
}

inline SequenceRecord make_sequence(std::uint64_t seed, std::uint32_t frames, std::uint32_t points) {
  SequenceRecord record;
  record.identity_seed = 0xABCDEF0000000000ull + seed;
  record.scan = static_cast<std::uint32_t>(seed % 5);
  for (std::uint32_t i = 0; i < frames; ++i) {
    record.poses.push_back(make_pose(static_cast<double>(seed) + i));
    record.frames.push_back(make_frame(static_cast<std::uint32_t>(seed) * 10 + i, points + i));
  }
  return record;
}

inline PairRecord make_pair(std::uint64_t seed, std::uint32_t points) {
  PairRecord record;
  record.identity_seed = 0x1234567890ull * (seed + 1);
  record.scan = static_cast<std::uint32_t>(seed % 3);
  record.source_index = 1 + static_cast<std::uint32_t>(seed % 5);
  record.target_index = 0;
  record.source_pose = make_pose(static_cast<double>(seed) + 0.5);
  record.target_pose = make_pose(-static_cast<double>(seed));
  record.source = make_frame(static_cast<std::uint32_t>(seed) * 2, points);
  record.target = make_frame(static_cast<std::uint32_t>(seed) * 2 + 1, points + 3);
  record.centroid = {1.0 + static_cast<double>(seed), -2.0, 301.5};
  record.truth.rotation = Quaternion::from_euler({3.0, -4.0, 5.0 + static_cast<double>(seed)});
  record.truth.translation = {0.25, -0.5, 0.75 * static_cast<double>(seed)};
  return record;
}

inline void expect_frame_eq(const SparseFrame& a, const SparseFrame& b) {
  EXPECT_EQ(a.version, b.version);
  ASSERT_EQ(a.count, b.count);
  EXPECT_EQ(a.sequence_number, b.sequence_number);
  EXPECT_EQ(a.capture_time_ns, b.capture_time_ns);
  EXPECT_EQ(a.sensor_id, b.sensor_id);
  EXPECT_EQ(a.frame_flags, b.frame_flags);
  EXPECT_EQ(a.checksum, b.checksum);
  for (std::uint32_t i = 0; i < a.count; ++i) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(a.xyz[i][c], b.xyz[i][c]) << "point " << i;
    ASSERT_EQ(a.point_flags[i], b.point_flags[i]) << "point " << i;
    ASSERT_EQ(a.confidence[i], b.confidence[i]) << "point " << i;
  }
  EXPECT_EQ(check(b), FrameCheck::kOk);
}

inline void expect_pose_eq(const HeadPose& a, const HeadPose& b) {
  EXPECT_EQ(a.euler.roll, b.euler.roll);
  EXPECT_EQ(a.euler.pitch, b.euler.pitch);
  EXPECT_EQ(a.euler.yaw, b.euler.yaw);
  EXPECT_EQ(a.translation, b.translation);
}

inline void expect_sequence_eq(const SequenceRecord& a, const SequenceRecord& b) {
  EXPECT_EQ(a.identity_seed, b.identity_seed);
  EXPECT_EQ(a.scan, b.scan);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    expect_pose_eq(a.poses[i], b.poses[i]);
    expect_frame_eq(a.frames[i], b.frames[i]);
  }
}

inline void expect_pair_eq(const PairRecord& a, const PairRecord& b) {
  EXPECT_EQ(a.identity_seed, b.identity_seed);
  EXPECT_EQ(a.scan, b.scan);
  EXPECT_EQ(a.source_index, b.source_index);
  EXPECT_EQ(a.target_index, b.target_index);
  expect_pose_eq(a.source_pose, b.source_pose);
  expect_pose_eq(a.target_pose, b.target_pose);
  expect_frame_eq(a.source, b.source);
  expect_frame_eq(a.target, b.target);
  EXPECT_EQ(a.centroid, b.centroid);
  EXPECT_EQ(a.truth.rotation.w, b.truth.rotation.w);
  EXPECT_EQ(a.truth.rotation.x, b.truth.rotation.x);
  EXPECT_EQ(a.truth.rotation.y, b.truth.rotation.y);
  EXPECT_EQ(a.truth.rotation.z, b.truth.rotation.z);
  EXPECT_EQ(a.truth.translation, b.truth.translation);
}

}  // namespace sparseface::test
