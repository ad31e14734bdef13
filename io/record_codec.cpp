#include "io/record_codec.h"

#include <cmath>
#include <cstring>
#include <iterator>
#include <string>

#include "common/byte_codec.h"

namespace sparseface::io_detail {
namespace {

using bytes::ByteReader;
using bytes::ByteWriter;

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
  return std::isfinite(pose.euler.roll) && std::isfinite(pose.euler.pitch) && std::isfinite(pose.euler.yaw) &&
         finite(pose.translation);
}

bool finite(const RigidTransform& t) {
  const Quaternion& q = t.rotation;
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && finite(t.translation);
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
    return corrupt(
        in, what + " has " + std::to_string(count) + " points, capacity is " + std::to_string(kSparseFrameCapacity));
  }
  if (std::size_t{count} * kBytesPerPoint > in.remaining()) {
    return corrupt(in, what + " needs " + std::to_string(std::size_t{count} * kBytesPerPoint) + " bytes for " +
                           std::to_string(count) + " points, payload has " + std::to_string(in.remaining()) + " left");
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

// IR frames (FORMAT.md, "IR frame record"): a 32-byte header, then the
// width * height used pixels row by row, 1 byte each at 8 bits, u16 LE at 10.
constexpr std::size_t kIrHeaderBytes = 8 + 8 + 4 + 4 + 4 + 4;

std::size_t ir_bytes_per_pixel(std::uint32_t bits) { return bits == 8 ? 1 : 2; }

// The header rule of frames/ir_frame.h (check_ir_header) as text, or
// nullptr when the header is fine: for payloads, which have no IrFrame yet.
const char* ir_header_problem(std::uint32_t width, std::uint32_t height, std::uint32_t bits) {
  const IrFrameCheck header = check_ir_header(width, height, bits);
  return header == IrFrameCheck::kOk ? nullptr : to_string(header);
}

std::string ir_size_text(std::uint32_t width, std::uint32_t height, std::uint32_t bits) {
  return std::to_string(width) + " x " + std::to_string(height) + " at " + std::to_string(bits) + " bits (capacity " +
         std::to_string(kIrFrameMaxWidth) + " x " + std::to_string(kIrFrameMaxHeight) + ", 8 or 10 bits)";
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

Status encode_ir_frame(const IrFrame& frame, std::vector<std::uint8_t>& out) {
  // The frame's own check decides; the messages only add where it failed.
  const std::size_t n = std::size_t{frame.width} * frame.height;
  switch (check(frame, true)) {
    case IrFrameCheck::kOk: break;
    case IrFrameCheck::kBadVersion:
      return invalid("IR frame version " + std::to_string(frame.version) + ", this build writes version " +
                     std::to_string(kIrFrameVersion));
    case IrFrameCheck::kBadSize:
    case IrFrameCheck::kBadBitDepth:
      return invalid(std::string("IR frame ") + ir_header_problem(frame.width, frame.height, frame.bits_per_pixel) +
                     ": " + ir_size_text(frame.width, frame.height, frame.bits_per_pixel));
    case IrFrameCheck::kNotValid:
      return invalid("IR frame not marked valid by its source (valid = " + std::to_string(frame.valid) + ")");
    case IrFrameCheck::kPixelOverflow: {
      const std::uint32_t limit = 1u << frame.bits_per_pixel;
      std::size_t i = 0;
      while (i < n && frame.pixels[i] < limit) ++i;
      return invalid("IR frame pixel (" + std::to_string(i % frame.width) + ", " + std::to_string(i / frame.width) +
                     ") is " + std::to_string(frame.pixels[i]) + ", over the " + std::to_string(frame.bits_per_pixel) +
                     "-bit depth");
    }
  }

  const std::size_t start = out.size();
  out.reserve(start + kIrHeaderBytes + n * ir_bytes_per_pixel(frame.bits_per_pixel));
  ByteWriter w(out);
  w.u64(frame.sequence_number);
  w.i64(frame.capture_time_ns);
  w.u32(frame.sensor_id);
  w.u32(frame.width);
  w.u32(frame.height);
  w.u32(frame.bits_per_pixel);
  // The pixels go in one resize rather than a push_back each: a VGA frame is
  // 300,000 of them.
  const std::size_t at = out.size();
  if (frame.bits_per_pixel == 8) {
    out.resize(at + n);
    for (std::size_t i = 0; i < n; ++i) out[at + i] = static_cast<std::uint8_t>(frame.pixels[i]);
  } else {
    out.resize(at + 2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      out[at + 2 * i] = static_cast<std::uint8_t>(frame.pixels[i]);
      out[at + 2 * i + 1] = static_cast<std::uint8_t>(frame.pixels[i] >> 8);
    }
  }
  return ok_status();
}

Status decode_ir_frame(std::span<const std::uint8_t> payload, IrFrame& out) {
  ByteReader in(payload);
  const std::uint64_t sequence_number = in.u64();
  const std::int64_t capture_time_ns = in.i64();
  const std::uint32_t sensor_id = in.u32();
  const std::uint32_t width = in.u32();
  const std::uint32_t height = in.u32();
  const std::uint32_t bits = in.u32();
  if (!in.ok()) return corrupt(in, "IR frame header ends early");
  if (const char* problem = ir_header_problem(width, height, bits)) {
    return corrupt(in, std::string("IR frame ") + problem + ": " + ir_size_text(width, height, bits));
  }
  const std::size_t n = std::size_t{width} * height;
  const std::size_t pixel_bytes = n * ir_bytes_per_pixel(bits);
  if (in.remaining() != pixel_bytes) {
    return corrupt(in, "IR frame of " + std::to_string(width) + " x " + std::to_string(height) + " at " +
                           std::to_string(bits) + " bits needs " + std::to_string(pixel_bytes) +
                           " pixel bytes, payload has " + std::to_string(in.remaining()));
  }

  const std::span<const std::uint8_t> pixels = payload.subspan(in.offset());
  const std::uint32_t limit = 1u << bits;
  if (bits == 8) {
    for (std::size_t i = 0; i < n; ++i) out.pixels[i] = pixels[i];
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto value = static_cast<std::uint16_t>(pixels[2 * i] | (pixels[2 * i + 1] << 8));
      if (value >= limit) {
        return Error{ErrorCode::kCorrupt, "payload byte " + std::to_string(in.offset() + 2 * i) + ": IR frame pixel (" +
                                              std::to_string(i % width) + ", " + std::to_string(i / width) + ") is " +
                                              std::to_string(value) + ", over the " + std::to_string(bits) +
                                              "-bit depth"};
      }
      out.pixels[i] = value;
    }
  }
  // The unused capacity is zero, not left over from the previous frame, so
  // the whole struct is the same bytes on every read.
  // memset rather than std::fill: the same at -O2, far faster in debug builds.
  std::memset(out.pixels + n, 0, (std::size(out.pixels) - n) * sizeof(out.pixels[0]));
  set_ir_frame_header(out, width, height, bits);
  out.sequence_number = sequence_number;
  out.capture_time_ns = capture_time_ns;
  out.sensor_id = sensor_id;
  out.valid = 1;
  return ok_status();
}

}  // namespace sparseface::io_detail
