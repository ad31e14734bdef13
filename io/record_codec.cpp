#include "io/record_codec.h"

#include <cmath>
#include <string>

#include "io/byte_codec.h"

namespace sparseface::io_detail {
namespace {

// Encoded sizes, used to bound counts before anything is allocated.
constexpr std::size_t kFrameFixedBytes = 8 + 8 + 4 + 4 + 4;
constexpr std::size_t kBytesPerPoint = 3 * 4 + 1 + 1;
constexpr std::size_t kPoseBytes = 6 * 8;

Error invalid(const std::string& what) { return Error{ErrorCode::kInvalidArgument, what}; }

Error corrupt(const ByteReader& in, const std::string& what) {
  return Error{ErrorCode::kCorrupt, "payload byte " + std::to_string(in.offset()) + ": " + what};
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

bool finite(const HeadPose& pose) {
  return std::isfinite(pose.euler.roll) && std::isfinite(pose.euler.pitch) &&
         std::isfinite(pose.euler.yaw) && finite(pose.translation);
}

bool finite(const RigidTransform& t) {
  const Quaternion& q = t.rotation;
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) &&
         finite(t.translation);
}

Status check_frame(const SparseFrame& frame, const std::string& what) {
  const FrameCheck result = check(frame);
  if (result == FrameCheck::kOk) return ok_status();
  std::string message = what + ": " + to_string(result);
  if (result == FrameCheck::kBadChecksum) message += " (frames must be sealed before writing)";
  return invalid(message);
}

void put_vector(ByteWriter& out, const Eigen::Vector3d& v) {
  out.f64(v.x());
  out.f64(v.y());
  out.f64(v.z());
}

void put_pose(ByteWriter& out, const HeadPose& pose) {
  out.f64(pose.euler.roll);
  out.f64(pose.euler.pitch);
  out.f64(pose.euler.yaw);
  put_vector(out, pose.translation);
}

void put_transform(ByteWriter& out, const RigidTransform& t) {
  out.f64(t.rotation.w);
  out.f64(t.rotation.x);
  out.f64(t.rotation.y);
  out.f64(t.rotation.z);
  put_vector(out, t.translation);
}

// Only the header fields that carry information and the first `count`
// points: the version is the file format's, the checksum is rebuilt by
// seal() on reading, and the unused capacity is never written.
void put_frame(ByteWriter& out, const SparseFrame& frame) {
  out.u64(frame.sequence_number);
  out.i64(frame.capture_time_ns);
  out.u32(frame.sensor_id);
  out.u32(frame.frame_flags);
  out.u32(frame.count);
  for (std::uint32_t i = 0; i < frame.count; ++i) {
    for (int c = 0; c < 3; ++c) out.f32(frame.xyz[i][c]);
  }
  out.bytes({frame.point_flags, frame.count});
  out.bytes({frame.confidence, frame.count});
}

Eigen::Vector3d get_vector(ByteReader& in) {
  const double x = in.f64();
  const double y = in.f64();
  const double z = in.f64();
  return {x, y, z};
}

Status get_pose(ByteReader& in, HeadPose& pose, const std::string& what) {
  pose.euler.roll = in.f64();
  pose.euler.pitch = in.f64();
  pose.euler.yaw = in.f64();
  pose.translation = get_vector(in);
  if (!in.ok()) return corrupt(in, what + " ends early");
  if (!finite(pose)) return corrupt(in, what + " has a non-finite value");
  return ok_status();
}

Status get_frame(ByteReader& in, SparseFrame& frame, const std::string& what) {
  frame = SparseFrame{};  // unused capacity zero, not left over from a previous record
  frame.sequence_number = in.u64();
  frame.capture_time_ns = in.i64();
  frame.sensor_id = in.u32();
  frame.frame_flags = in.u32();
  const std::uint32_t count = in.u32();
  if (!in.ok()) return corrupt(in, what + " header ends early");
  if (count > kSparseFrameCapacity) {
    return corrupt(in, what + " has " + std::to_string(count) + " points, capacity is " +
                           std::to_string(kSparseFrameCapacity));
  }
  if (std::size_t{count} * kBytesPerPoint > in.remaining()) {
    return corrupt(in, what + " needs " + std::to_string(std::size_t{count} * kBytesPerPoint) +
                           " bytes for " + std::to_string(count) + " points, payload has " +
                           std::to_string(in.remaining()) + " left");
  }
  frame.count = count;
  for (std::uint32_t i = 0; i < count; ++i) {
    for (int c = 0; c < 3; ++c) {
      frame.xyz[i][c] = in.f32();
      if (!std::isfinite(frame.xyz[i][c])) {
        return corrupt(in, what + " point " + std::to_string(i) + " has a non-finite coordinate");
      }
    }
  }
  in.bytes({frame.point_flags, count});
  in.bytes({frame.confidence, count});
  if (!in.ok()) return corrupt(in, what + " points end early");
  seal(frame);
  return ok_status();
}

Status expect_end(const ByteReader& in) {
  if (in.remaining() != 0) {
    return corrupt(in, std::to_string(in.remaining()) + " bytes left over after the record");
  }
  return ok_status();
}

}  // namespace

Status encode_sequence(const SequenceRecord& record, std::vector<std::uint8_t>& out) {
  if (record.poses.size() != record.frames.size()) {
    return invalid("sequence has " + std::to_string(record.poses.size()) + " poses for " +
                   std::to_string(record.frames.size()) + " frames");
  }
  if (record.frames.size() > UINT32_MAX) return invalid("sequence has too many frames");
  for (std::size_t i = 0; i < record.frames.size(); ++i) {
    if (!finite(record.poses[i])) return invalid("pose " + std::to_string(i) + " has a non-finite value");
    if (Status s = check_frame(record.frames[i], "frame " + std::to_string(i)); !s) return s;
  }

  ByteWriter w(out);
  w.u64(record.identity_seed);
  w.u32(record.scan);
  w.u32(static_cast<std::uint32_t>(record.frames.size()));
  for (std::size_t i = 0; i < record.frames.size(); ++i) {
    put_pose(w, record.poses[i]);
    put_frame(w, record.frames[i]);
  }
  return ok_status();
}

Status encode_pair(const PairRecord& record, std::vector<std::uint8_t>& out) {
  if (!finite(record.source_pose)) return invalid("source pose has a non-finite value");
  if (!finite(record.target_pose)) return invalid("target pose has a non-finite value");
  if (!finite(record.centroid)) return invalid("centroid has a non-finite value");
  if (!finite(record.truth)) return invalid("ground-truth transform has a non-finite value");
  if (Status s = check_frame(record.source, "source frame"); !s) return s;
  if (Status s = check_frame(record.target, "target frame"); !s) return s;

  ByteWriter w(out);
  w.u64(record.identity_seed);
  w.u32(record.scan);
  w.u32(record.source_index);
  w.u32(record.target_index);
  put_pose(w, record.source_pose);
  put_pose(w, record.target_pose);
  put_frame(w, record.source);
  put_frame(w, record.target);
  put_vector(w, record.centroid);
  put_transform(w, record.truth);
  return ok_status();
}

Status decode_sequence(std::span<const std::uint8_t> payload, SequenceRecord& out) {
  ByteReader in(payload);
  out.identity_seed = in.u64();
  out.scan = in.u32();
  const std::uint32_t frame_count = in.u32();
  if (!in.ok()) return corrupt(in, "sequence header ends early");
  // Bound the count by the bytes present before allocating for it.
  if (std::size_t{frame_count} * (kPoseBytes + kFrameFixedBytes) > in.remaining()) {
    return corrupt(in, "sequence claims " + std::to_string(frame_count) + " frames, payload has " +
                           std::to_string(in.remaining()) + " bytes left");
  }
  out.poses.assign(frame_count, HeadPose{});
  out.frames.resize(frame_count);
  for (std::uint32_t i = 0; i < frame_count; ++i) {
    const std::string index = std::to_string(i);
    if (Status s = get_pose(in, out.poses[i], "pose " + index); !s) return s;
    if (Status s = get_frame(in, out.frames[i], "frame " + index); !s) return s;
  }
  return expect_end(in);
}

Status decode_pair(std::span<const std::uint8_t> payload, PairRecord& out) {
  ByteReader in(payload);
  out.identity_seed = in.u64();
  out.scan = in.u32();
  out.source_index = in.u32();
  out.target_index = in.u32();
  if (!in.ok()) return corrupt(in, "pair header ends early");
  if (Status s = get_pose(in, out.source_pose, "source pose"); !s) return s;
  if (Status s = get_pose(in, out.target_pose, "target pose"); !s) return s;
  if (Status s = get_frame(in, out.source, "source frame"); !s) return s;
  if (Status s = get_frame(in, out.target, "target frame"); !s) return s;
  out.centroid = get_vector(in);
  out.truth.rotation.w = in.f64();
  out.truth.rotation.x = in.f64();
  out.truth.rotation.y = in.f64();
  out.truth.rotation.z = in.f64();
  out.truth.translation = get_vector(in);
  if (!in.ok()) return corrupt(in, "pair ground truth ends early");
  if (!finite(out.centroid)) return corrupt(in, "centroid has a non-finite value");
  if (!finite(out.truth)) return corrupt(in, "ground-truth transform has a non-finite value");
  return expect_end(in);
}

}  // namespace sparseface::io_detail
