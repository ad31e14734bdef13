// DatasetWriter: header, then one framed record per append(), then the
// trailer on close() (layout in FORMAT.md).
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>
#include <utility>

#include "common/byte_codec.h"
#include "io/dataset_file.h"
#include "io/dataset_format.h"
#include "io/record_codec.h"

namespace sparseface {
namespace {

using bytes::ByteWriter;
using bytes::crc32_of;

std::string errno_text() { return std::strerror(errno); }

// length + crc32(length), the opening of every record and of the trailer.
void put_frame_header(std::vector<std::uint8_t>& out, std::uint32_t length) {
  std::vector<std::uint8_t> length_bytes;
  ByteWriter(length_bytes).u32(length);
  ByteWriter w(out);
  w.bytes(length_bytes);
  w.u32(crc32_of(length_bytes));
}

}  // namespace

DatasetWriter::DatasetWriter(std::filesystem::path path, std::filesystem::path partial_path, DatasetKind kind,
                             std::ofstream file)
    : path_(std::move(path)), partial_path_(std::move(partial_path)), kind_(kind), file_(std::move(file)) {}

Result<DatasetWriter> DatasetWriter::create(const std::filesystem::path& path, DatasetKind kind) {
  if (kind != DatasetKind::kSequences && kind != DatasetKind::kPairs && kind != DatasetKind::kIrFrames) {
    return Error{ErrorCode::kInvalidArgument,
                 path.string() + ": unknown dataset kind " + std::to_string(static_cast<std::uint32_t>(kind))};
  }
  std::filesystem::path partial = path;
  partial += ".partial";
  std::ofstream file(partial, std::ios::binary | std::ios::trunc);
  if (!file) {
    return Error{ErrorCode::kIo, partial.string() + ": cannot open for writing: " + errno_text()};
  }

  DatasetWriter writer(path, partial, kind, std::move(file));
  std::vector<std::uint8_t> header;
  ByteWriter w(header);
  w.bytes(io_detail::kFileMagic);
  w.u32(io_detail::kFormatVersion);
  w.u32(static_cast<std::uint32_t>(kind));
  w.u32(crc32_of(header));
  if (Status s = writer.write_bytes(header, "the file header"); !s) return s.error();
  return writer;
}

Status DatasetWriter::append(const SequenceRecord& record) {
  if (Status s = check_can_append(DatasetKind::kSequences); !s) return s;
  payload_.clear();
  if (Status s = io_detail::encode_sequence(record, payload_); !s) return refuse(s.error());
  return write_record();
}

Status DatasetWriter::append(const PairRecord& record) {
  if (Status s = check_can_append(DatasetKind::kPairs); !s) return s;
  payload_.clear();
  if (Status s = io_detail::encode_pair(record, payload_); !s) return refuse(s.error());
  return write_record();
}

Status DatasetWriter::append(const IrFrame& frame) {
  if (Status s = check_can_append(DatasetKind::kIrFrames); !s) return s;
  payload_.clear();
  if (Status s = io_detail::encode_ir_frame(frame, payload_); !s) return refuse(s.error());
  return write_record();
}

Status DatasetWriter::check_can_append(DatasetKind record_kind) const {
  if (closed_) return Error{ErrorCode::kInvalidArgument, path_.string() + ": append after close"};
  if (broken_) return broken_error();
  if (record_kind != kind_) {
    return refuse(Error{ErrorCode::kInvalidArgument, std::string("a ") + to_string(record_kind) +
                                                         " record cannot go into a file of " + to_string(kind_)});
  }
  return ok_status();
}

Error DatasetWriter::refuse(const Error& why) const {
  return Error{why.code,
               partial_path_.string() + ": record " + std::to_string(records_) + " not written: " + why.message};
}

Status DatasetWriter::write_record() {
  if (payload_.size() > io_detail::kMaxPayloadBytes) {
    return refuse(Error{ErrorCode::kInvalidArgument, std::to_string(payload_.size()) + " bytes, the format allows " +
                                                         std::to_string(io_detail::kMaxPayloadBytes)});
  }
  std::vector<std::uint8_t> framing;
  put_frame_header(framing, static_cast<std::uint32_t>(payload_.size()));
  const std::string what = "record " + std::to_string(records_);
  if (Status s = write_bytes(framing, what.c_str()); !s) return s;
  if (Status s = write_bytes(payload_, what.c_str()); !s) return s;
  std::vector<std::uint8_t> crc;
  ByteWriter(crc).u32(crc32_of(payload_));
  if (Status s = write_bytes(crc, what.c_str()); !s) return s;
  ++records_;
  return ok_status();
}

Status DatasetWriter::close() {
  if (closed_) return Error{ErrorCode::kInvalidArgument, path_.string() + ": already closed"};
  closed_ = true;  // whatever happens next, no more records go in
  if (broken_) return broken_error();

  std::vector<std::uint8_t> trailer;
  put_frame_header(trailer, io_detail::kEndMarker);
  ByteWriter w(trailer);
  w.bytes(io_detail::kTrailerMagic);
  w.u64(records_);
  w.u32(crc32_of(trailer));
  if (Status s = write_bytes(trailer, "the trailer"); !s) return s;

  file_.close();
  if (!file_) {
    return Error{ErrorCode::kIo, partial_path_.string() + ": closing failed: " + errno_text()};
  }
  std::error_code ec;
  std::filesystem::rename(partial_path_, path_, ec);
  if (ec) {
    return Error{ErrorCode::kIo, partial_path_.string() + ": cannot rename to " + path_.string() + ": " + ec.message()};
  }
  return ok_status();
}

Error DatasetWriter::broken_error() const {
  return Error{ErrorCode::kIo, partial_path_.string() + ": an earlier write failed; the file stays incomplete"};
}

Status DatasetWriter::write_bytes(std::span<const std::uint8_t> bytes, const char* what) {
  file_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!file_) {
    broken_ = true;  // part of a record may be on disk: nothing may follow it
    return Error{ErrorCode::kIo, partial_path_.string() + ": writing " + what + " at byte " + std::to_string(offset_) +
                                     " failed: " + errno_text()};
  }
  offset_ += bytes.size();
  return ok_status();
}

}  // namespace sparseface
