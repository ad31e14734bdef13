// SparseFrame: seal() and the boundary check().
#include "frames/sparse_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

namespace sparseface {
namespace {

// A frame is 57 KB: keep it off the test's stack.
std::unique_ptr<SparseFrame> sealed_frame(std::uint32_t count = 1000) {
  // Value-initialised: the arrays start zeroed (the default constructor is implicit).
  auto frame = std::make_unique<SparseFrame>();
  frame->version = kSparseFrameVersion;
  frame->count = count;
  frame->sequence_number = 42;
  frame->capture_time_ns = 123'456'789;
  frame->sensor_id = 7;
  for (std::uint32_t i = 0; i < count; ++i) {
    frame->xyz[i][0] = -50.0f + 0.1f * static_cast<float>(i % 1000);
    frame->xyz[i][1] = 20.0f - 0.05f * static_cast<float>(i);
    frame->xyz[i][2] = 300.0f + static_cast<float>(i % 7);
    frame->point_flags[i] = static_cast<std::uint8_t>(i % 4);
    frame->confidence[i] = static_cast<std::uint8_t>(255 - i % 200);
  }
  seal(*frame);
  return frame;
}

TEST(SparseFrame, SealedFramePasses) {
  EXPECT_EQ(check(*sealed_frame()), FrameCheck::kOk);
  EXPECT_EQ(check(*sealed_frame(0)), FrameCheck::kOk);
  EXPECT_EQ(check(*sealed_frame(static_cast<std::uint32_t>(kSparseFrameCapacity))), FrameCheck::kOk);
}

TEST(SparseFrame, BadVersionIsRejected) {
  auto frame = sealed_frame();
  frame->version = kSparseFrameVersion + 1;
  EXPECT_EQ(check(*frame), FrameCheck::kBadVersion);
}

TEST(SparseFrame, CountAboveCapacityIsRejected) {
  auto frame = sealed_frame();
  frame->count = static_cast<std::uint32_t>(kSparseFrameCapacity) + 1;
  EXPECT_EQ(check(*frame), FrameCheck::kBadCount);
  frame->count = std::numeric_limits<std::uint32_t>::max();
  EXPECT_EQ(check(*frame), FrameCheck::kBadCount);
}

TEST(SparseFrame, SealingAnOverfullCountStaysInsideTheFrame) {
  // A producer bug, but seal() must not read past the frame (ASan checks).
  auto frame = sealed_frame();
  frame->count = 1'000'000;
  seal(*frame);
  EXPECT_EQ(check(*frame), FrameCheck::kBadCount);
}

TEST(SparseFrame, NonFiniteCoordinateIsRejected) {
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                          -std::numeric_limits<float>::infinity()}) {
    auto frame = sealed_frame();
    frame->xyz[999][2] = bad;
    seal(*frame);  // even with a valid checksum
    EXPECT_EQ(check(*frame), FrameCheck::kNonFinite);
  }
  // Past count a NaN is not part of the frame.
  auto frame = sealed_frame(10);
  frame->xyz[10][0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(check(*frame), FrameCheck::kOk);
}

TEST(SparseFrame, FlippedByteFailsTheChecksum) {
  // One flipped bit in each checksummed part: header, points, flags, confidence.
  const auto flip = [](void* p) { *static_cast<unsigned char*>(p) ^= 0x01u; };
  {
    auto frame = sealed_frame();
    flip(&frame->sequence_number);
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
  {
    auto frame = sealed_frame();
    flip(&frame->capture_time_ns);
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
  {
    auto frame = sealed_frame();
    flip(&frame->xyz[500][1]);  // lowest mantissa byte: still finite
    ASSERT_TRUE(std::isfinite(frame->xyz[500][1]));
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
  {
    auto frame = sealed_frame();
    flip(&frame->point_flags[999]);
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
  {
    auto frame = sealed_frame();
    flip(&frame->confidence[0]);
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
  {
    auto frame = sealed_frame();
    frame->checksum ^= 0x80000000u;
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
  {
    // Shrinking count is caught too (count is in the hashed header).
    auto frame = sealed_frame();
    frame->count -= 1;
    EXPECT_EQ(check(*frame), FrameCheck::kBadChecksum);
  }
}

TEST(SparseFrame, BytesPastCountAreNotChecksummed) {
  auto frame = sealed_frame(10);
  frame->confidence[10] ^= 0xffu;
  frame->xyz[11][0] = 1.0f;
  EXPECT_EQ(check(*frame), FrameCheck::kOk);
}

TEST(SparseFrame, ReasonsHaveNames) {
  EXPECT_STREQ(to_string(FrameCheck::kOk), "ok");
  EXPECT_STREQ(to_string(FrameCheck::kBadChecksum), "checksum mismatch");
}

}  // namespace
}  // namespace sparseface
