#include "frames/sparse_frame.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/crc32.h"

namespace sparseface {
namespace {

std::uint32_t frame_crc(const SparseFrame& f, std::uint32_t count) {
  // Never hash past the arrays: seal() runs on whatever count a producer set,
  // and check() rejects an overfull count before it compares checksums.
  count = std::min(count, static_cast<std::uint32_t>(kSparseFrameCapacity));
  // Header fields one by one (not the struct bytes: padding is not ours to hash).
  bytes::Crc32 crc;
  const auto add = [&crc](const void* p, std::size_t n) { crc.add(p, n); };
  add(&f.version, sizeof f.version);
  add(&f.count, sizeof f.count);
  add(&f.sequence_number, sizeof f.sequence_number);
  add(&f.capture_time_ns, sizeof f.capture_time_ns);
  add(&f.sensor_id, sizeof f.sensor_id);
  add(&f.frame_flags, sizeof f.frame_flags);
  add(f.xyz, sizeof(float) * 3 * count);
  add(f.point_flags, count);
  add(f.confidence, count);
  return crc.value();
}

}  // namespace

const char* to_string(FrameCheck check) {
  switch (check) {
    case FrameCheck::kOk: return "ok";
    case FrameCheck::kBadVersion: return "unsupported frame version";
    case FrameCheck::kBadCount: return "point count exceeds capacity";
    case FrameCheck::kNonFinite: return "non-finite coordinate";
    case FrameCheck::kBadChecksum: return "checksum mismatch";
  }
  return "unknown";
}

void seal(SparseFrame& frame) {
  frame.version = kSparseFrameVersion;
  frame.checksum = frame_crc(frame, frame.count);
}

FrameCheck check(const SparseFrame& frame) {
  if (frame.version != kSparseFrameVersion) return FrameCheck::kBadVersion;
  if (frame.count > kSparseFrameCapacity) return FrameCheck::kBadCount;
  for (std::uint32_t i = 0; i < frame.count; ++i) {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(frame.xyz[i][c])) return FrameCheck::kNonFinite;
    }
  }
  if (frame_crc(frame, frame.count) != frame.checksum) return FrameCheck::kBadChecksum;
  return FrameCheck::kOk;
}

}  // namespace sparseface
