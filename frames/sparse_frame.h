// SparseFrame: one frame of sparse depth, the type that travels between the
// capture stage and the pipeline (through shared memory, so it follows the
// design card's rule: fixed capacity, trivially copyable, versioned, a
// sequence number, a steady-clock timestamp and a checksum; nothing in it
// points outside itself).
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace sparseface {

inline constexpr std::uint32_t kSparseFrameVersion = 1;
inline constexpr std::size_t kSparseFrameCapacity = 4096;

// Per-point flags. The synthetic ones are ground truth the simulator knows
// (a real sensor cannot tell), used by tests and evaluation only.
enum PointFlag : std::uint8_t {
  kPointNoisy = 1u << 0,     // synthetic: moved along its ray by sensor noise
  kPointOccluder = 1u << 1,  // synthetic: lies on an occluder, not the face
};

// Why a frame was rejected at a boundary.
enum class FrameCheck : std::uint8_t {
  kOk = 0,
  kBadVersion,
  kBadCount,
  kNonFinite,
  kBadChecksum,
};
const char* to_string(FrameCheck check);

struct SparseFrame {
  std::uint32_t version = kSparseFrameVersion;
  std::uint32_t count = 0;            // valid points, <= kSparseFrameCapacity
  std::uint64_t sequence_number = 0;  // frame counter of the source
  std::int64_t capture_time_ns = 0;   // steady clock
  std::uint32_t sensor_id = 0;
  std::uint32_t frame_flags = 0;       // reserved, 0
  float xyz[kSparseFrameCapacity][3];  // mm, camera frame (x right, y down, z forward)
  std::uint8_t point_flags[kSparseFrameCapacity];
  std::uint8_t confidence[kSparseFrameCapacity];  // 0..255, 255 = sure
  std::uint32_t checksum = 0;                     // CRC-32 of the header and the first `count` points; see seal()
};
static_assert(std::is_trivially_copyable_v<SparseFrame>);
static_assert(std::is_standard_layout_v<SparseFrame>);

// Computes and stores the checksum (call after filling a frame).
void seal(SparseFrame& frame);
// Checks version, count, finiteness and checksum; never trusts the input.
FrameCheck check(const SparseFrame& frame);

}  // namespace sparseface
