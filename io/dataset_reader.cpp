// DatasetReader: checks the header on open, then walks the file one framed
// record at a time, verifying each length and payload checksum before it
// decodes anything, and ends only at a valid trailer (layout in FORMAT.md).
#include <algorithm>
#include <cerrno>
#include <cstdio>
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

using bytes::ByteReader;
using bytes::crc32_of;

std::string hex(std::uint32_t v) {
  char text[11];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

std::string bytes_text(std::uint64_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

}  // namespace

DatasetReader::DatasetReader(std::filesystem::path path, std::ifstream file, std::uint64_t file_size, DatasetKind kind)
    : path_(std::move(path)),
      file_(std::move(file)),
      file_size_(file_size),
      kind_(kind),
      offset_(io_detail::kHeaderBytes) {}

Result<DatasetReader> DatasetReader::open(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream file(path, std::ios::binary);
  if (!file) return Error{ErrorCode::kIo, name + ": cannot open for reading: " + std::strerror(errno)};
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return Error{ErrorCode::kIo, name + ": cannot get the file size: " + ec.message()};

  std::array<std::uint8_t, io_detail::kHeaderBytes> header{};
  const std::size_t have = static_cast<std::size_t>(std::min<std::uint64_t>(size, header.size()));
  file.read(reinterpret_cast<char*>(header.data()), static_cast<std::streamsize>(have));
  if (static_cast<std::size_t>(file.gcount()) != have) {
    return Error{ErrorCode::kIo, name + ": reading the header failed: " + std::strerror(errno)};
  }

  // Checked in the order a reader can trust them: the magic says whose file
  // this is, the version (fixed at byte 8 in every version) says whether the
  // rest is laid out as this build expects, and only then the checksum.
  const auto& magic = io_detail::kFileMagic;
  const std::size_t magic_have = std::min(have, magic.size());
  if (!std::equal(header.begin(), header.begin() + static_cast<std::ptrdiff_t>(magic_have), magic.begin())) {
    return Error{ErrorCode::kCorrupt, name + ": byte 0: not a sparseface dataset file (bad magic)"};
  }
  if (have < 12) {
    return Error{ErrorCode::kTruncated, name + ": file ends at byte " + std::to_string(have) + ", inside the " +
                                            std::to_string(io_detail::kHeaderBytes) + "-byte header"};
  }
  ByteReader fields(std::span<const std::uint8_t>(header).subspan(8, have - 8));
  const std::uint32_t version = fields.u32();
  if (version != io_detail::kFormatVersion) {
    return Error{ErrorCode::kVersion, name + ": byte 8: format version " + std::to_string(version) +
                                          ", this build reads version " + std::to_string(io_detail::kFormatVersion)};
  }
  if (have < io_detail::kHeaderBytes) {
    return Error{ErrorCode::kTruncated, name + ": file ends at byte " + std::to_string(have) + ", inside the " +
                                            std::to_string(io_detail::kHeaderBytes) + "-byte header"};
  }
  const std::uint32_t kind = fields.u32();
  const std::uint32_t stored_crc = fields.u32();
  const std::uint32_t crc = crc32_of(std::span<const std::uint8_t>(header).first(io_detail::kHeaderCrcOffset));
  if (stored_crc != crc) {
    return Error{ErrorCode::kCorrupt, name + ": byte 16: header checksum mismatch (stored " + hex(stored_crc) +
                                          ", computed " + hex(crc) + ")"};
  }
  if (kind != static_cast<std::uint32_t>(DatasetKind::kSequences) &&
      kind != static_cast<std::uint32_t>(DatasetKind::kPairs) &&
      kind != static_cast<std::uint32_t>(DatasetKind::kIrFrames)) {
    return Error{ErrorCode::kCorrupt, name + ": byte 12: unknown dataset kind " + std::to_string(kind)};
  }
  return DatasetReader(path, std::move(file), size, static_cast<DatasetKind>(kind));
}

Result<bool> DatasetReader::next(SequenceRecord& out) {
  Result<bool> more = next_payload(DatasetKind::kSequences);
  if (!more || !*more) return more;
  if (Status s = io_detail::decode_sequence(payload_, out); !s) return fail(s.error().code, s.error().message);
  ++records_;
  return true;
}

Result<bool> DatasetReader::next(PairRecord& out) {
  Result<bool> more = next_payload(DatasetKind::kPairs);
  if (!more || !*more) return more;
  if (Status s = io_detail::decode_pair(payload_, out); !s) return fail(s.error().code, s.error().message);
  ++records_;
  return true;
}

Result<bool> DatasetReader::next(IrFrame& out) {
  Result<bool> more = next_payload(DatasetKind::kIrFrames);
  if (!more || !*more) return more;
  if (Status s = io_detail::decode_ir_frame(payload_, out); !s) return fail(s.error().code, s.error().message);
  ++records_;
  return true;
}

Result<bool> DatasetReader::next_payload(DatasetKind wanted) {
  if (failure_) return *failure_;
  if (wanted != kind_) {
    // The caller's mistake, not the file's: the reader stays usable.
    return Error{ErrorCode::kInvalidArgument,
                 path_.string() + ": the file holds " + to_string(kind_) + ", not " + to_string(wanted)};
  }
  if (finished_) return false;

  record_offset_ = offset_;
  const std::uint64_t left = file_size_ - offset_;
  if (left < io_detail::kFrameHeaderBytes) {
    return fail(ErrorCode::kTruncated, left == 0
                                           ? "file ends with no trailer"
                                           : "file ends " + bytes_text(left) + " into the " +
                                                 std::to_string(io_detail::kFrameHeaderBytes) + "-byte record header");
  }
  std::array<std::uint8_t, io_detail::kFrameHeaderBytes> frame_header{};
  if (!read_exact(frame_header)) return fail(ErrorCode::kIo, "reading the record header failed");
  ByteReader header(frame_header);
  const std::uint32_t length = header.u32();
  const std::uint32_t stored_length_crc = header.u32();
  const std::uint32_t length_crc = crc32_of(std::span<const std::uint8_t>(frame_header).first(4));
  if (stored_length_crc != length_crc) {
    return fail(ErrorCode::kCorrupt, "record length checksum mismatch (length field " + std::to_string(length) +
                                         ", stored " + hex(stored_length_crc) + ", computed " + hex(length_crc) + ")");
  }
  if (length == io_detail::kEndMarker) return read_trailer();
  if (length > io_detail::kMaxPayloadBytes) {
    return fail(ErrorCode::kCorrupt, "record length " + std::to_string(length) + " exceeds the format's limit " +
                                         std::to_string(io_detail::kMaxPayloadBytes));
  }

  const std::uint64_t needed = std::uint64_t{length} + io_detail::kPayloadCrcBytes;
  const std::uint64_t present = file_size_ - offset_;
  if (present < needed) {
    return fail(ErrorCode::kTruncated,
                "record needs " + bytes_text(needed) + " after its header, file has " + bytes_text(present));
  }
  payload_.resize(length);
  std::array<std::uint8_t, io_detail::kPayloadCrcBytes> crc_bytes{};
  if (!read_exact(payload_) || !read_exact(crc_bytes)) return fail(ErrorCode::kIo, "reading the record failed");
  const std::uint32_t stored_crc = ByteReader(crc_bytes).u32();
  const std::uint32_t crc = crc32_of(payload_);
  if (stored_crc != crc) {
    return fail(ErrorCode::kCorrupt,
                "payload checksum mismatch (stored " + hex(stored_crc) + ", computed " + hex(crc) + ")");
  }
  return true;
}

Result<bool> DatasetReader::read_trailer() {
  constexpr std::size_t kRest = io_detail::kTrailerBytes - io_detail::kFrameHeaderBytes;
  const std::uint64_t left = file_size_ - offset_;
  if (left < kRest) {
    return fail_trailer(ErrorCode::kTruncated, "file ends " + bytes_text(io_detail::kFrameHeaderBytes + left) +
                                                   " into the " + std::to_string(io_detail::kTrailerBytes) +
                                                   "-byte trailer");
  }
  std::array<std::uint8_t, io_detail::kTrailerBytes> trailer{};
  // The end marker and its crc were checked already; rebuild them for the
  // trailer's own checksum, which covers them too.
  std::vector<std::uint8_t> opening;
  bytes::ByteWriter w(opening);
  w.u32(io_detail::kEndMarker);
  w.u32(crc32_of(std::span<const std::uint8_t>(opening).first(4)));
  std::copy(opening.begin(), opening.end(), trailer.begin());
  if (!read_exact(std::span<std::uint8_t>(trailer).subspan(io_detail::kFrameHeaderBytes))) {
    return fail_trailer(ErrorCode::kIo, "reading the trailer failed");
  }

  ByteReader in(std::span<const std::uint8_t>(trailer).subspan(io_detail::kFrameHeaderBytes));
  std::array<std::uint8_t, 8> magic{};
  in.bytes(magic);
  const std::uint64_t count = in.u64();
  const std::uint32_t stored_crc = in.u32();
  const std::uint32_t crc = crc32_of(std::span<const std::uint8_t>(trailer).first(io_detail::kTrailerBytes - 4));
  if (stored_crc != crc) {
    return fail_trailer(ErrorCode::kCorrupt,
                        "trailer checksum mismatch (stored " + hex(stored_crc) + ", computed " + hex(crc) + ")");
  }
  if (magic != io_detail::kTrailerMagic) return fail_trailer(ErrorCode::kCorrupt, "bad trailer magic");
  if (count != records_) {
    return fail_trailer(ErrorCode::kCorrupt,
                        "trailer says " + std::to_string(count) + " records, the file has " + std::to_string(records_));
  }
  if (offset_ != file_size_) {
    return fail_trailer(ErrorCode::kCorrupt, bytes_text(file_size_ - offset_) + " after the trailer");
  }
  finished_ = true;
  return false;
}

Error DatasetReader::fail(ErrorCode code, const std::string& what) {
  // Records are numbered from 0; record_offset_ is where the failing one starts.
  failure_ = Error{code, path_.string() + ": record " + std::to_string(records_) + " at byte " +
                             std::to_string(record_offset_) + ": " + what};
  return *failure_;
}

Error DatasetReader::fail_trailer(ErrorCode code, const std::string& what) {
  failure_ = Error{code, path_.string() + ": trailer at byte " + std::to_string(record_offset_) + " (after " +
                             std::to_string(records_) + " records): " + what};
  return *failure_;
}

bool DatasetReader::read_exact(std::span<std::uint8_t> out) {
  file_.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size()));
  if (static_cast<std::size_t>(file_.gcount()) != out.size()) return false;
  offset_ += out.size();
  return true;
}

}  // namespace sparseface
