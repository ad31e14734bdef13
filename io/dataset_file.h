// Dataset files: SequenceRecord or PairRecord values (synth/records.h), or
// raw IR frames (capture/ir_frame.h, "recordings"), in a versioned,
// checksummed, little-endian binary format, written and read one record at a
// time. The layout is in io/FORMAT.md.
//
// Writing goes to "<path>.partial", renamed to <path> only by close(), so an
// interrupted job never leaves a file that looks complete. The same records
// always give the same bytes (no timestamps, no padding), so files can be
// compared and hashed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <span>
#include <vector>

// Only the header-only struct: capture links io, not the other way round.
#include "frames/ir_frame.h"
#include "common/result.h"
#include "io/records.h"

namespace sparseface {

// What a file holds; one kind per file. The values are the on-disk codes.
enum class DatasetKind : std::uint32_t {
  kSequences = 1,
  kPairs = 2,
  kIrFrames = 3,  // a recording: raw IR frames in capture order
};
const char* to_string(DatasetKind kind);

class DatasetWriter {
 public:
  // Creates (or replaces) "<path>.partial" and writes the file header.
  static Result<DatasetWriter> create(const std::filesystem::path& path, DatasetKind kind);

  DatasetWriter(DatasetWriter&&) = default;
  DatasetWriter& operator=(DatasetWriter&&) = default;
  // Without close() the ".partial" file stays behind, marked incomplete by
  // its missing trailer and its name.
  ~DatasetWriter() = default;

  // Appends one record. Frames must be sealed and valid (check() == kOk),
  // poses finite, and a sequence needs one pose per frame; a record that
  // fails these is rejected (kInvalidArgument) and nothing is written, so
  // the writer stays usable.
  Status append(const SequenceRecord& record);
  Status append(const PairRecord& record);
  // An IR frame must pass what check(frame, true) checks (capture/ir_frame.h):
  // current version, 1..capacity width and height, 8 or 10 bits, valid == 1,
  // every used pixel below 2^bits. Pixels past width * height are not written.
  Status append(const IrFrame& frame);

  // Writes the trailer, flushes and renames "<path>.partial" to <path>.
  Status close();

  DatasetKind kind() const { return kind_; }
  std::uint64_t records_written() const { return records_; }

 private:
  DatasetWriter(std::filesystem::path path, std::filesystem::path partial_path, DatasetKind kind, std::ofstream file);
  Status check_can_append(DatasetKind record_kind) const;
  // An error about the record being appended, with the file and its index.
  Error refuse(const Error& why) const;
  Status write_record();
  Status write_bytes(std::span<const std::uint8_t> bytes, const char* what);
  Error broken_error() const;

  std::filesystem::path path_;
  std::filesystem::path partial_path_;
  DatasetKind kind_;
  std::ofstream file_;
  std::vector<std::uint8_t> payload_;  // reused between records
  std::uint64_t records_ = 0;
  std::uint64_t offset_ = 0;  // bytes written so far, for messages
  bool closed_ = false;
  bool broken_ = false;  // a write failed part-way
};

class DatasetReader {
 public:
  // Opens a file and checks its header (magic, version, header crc, kind).
  static Result<DatasetReader> open(const std::filesystem::path& path);

  DatasetKind kind() const { return kind_; }
  std::uint64_t records_read() const { return records_; }

  // Reads the next record into `out`: true when one was read, false at the
  // clean end (trailer found, record count matches, nothing after it). After
  // an error in the file every later call returns that error; `out` is then
  // unspecified. Asking for the other kind than the file holds is
  // kInvalidArgument and leaves the reader where it was.
  Result<bool> next(SequenceRecord& out);
  Result<bool> next(PairRecord& out);
  // Fills every field of `out`: version and valid = 1 as the writer required
  // them, the pixels past width * height zero, so a frame reads back exactly
  // (every byte of the struct) as a zero-initialised frame that was written.
  Result<bool> next(IrFrame& out);

 private:
  DatasetReader(std::filesystem::path path, std::ifstream file, std::uint64_t file_size, DatasetKind kind);
  // Reads the next record's payload into payload_, or the trailer. Result:
  // true = payload ready, false = clean end.
  Result<bool> next_payload(DatasetKind wanted);
  Result<bool> read_trailer();
  // Record the first error in the file (sticky) with its place in the file.
  Error fail(ErrorCode code, const std::string& what);
  Error fail_trailer(ErrorCode code, const std::string& what);
  bool read_exact(std::span<std::uint8_t> out);

  std::filesystem::path path_;
  std::ifstream file_;
  std::uint64_t file_size_ = 0;
  DatasetKind kind_;
  std::vector<std::uint8_t> payload_;  // reused between records
  std::uint64_t records_ = 0;
  std::uint64_t offset_ = 0;         // where the next read starts
  std::uint64_t record_offset_ = 0;  // where the record being read starts
  bool finished_ = false;
  std::optional<Error> failure_;
};

// Whole-file conveniences.
Result<std::vector<SequenceRecord>> read_all_sequences(const std::filesystem::path& path);
Result<std::vector<PairRecord>> read_all_pairs(const std::filesystem::path& path);
Status write_sequences(const std::filesystem::path& path, std::span<const SequenceRecord> records);
Status write_pairs(const std::filesystem::path& path, std::span<const PairRecord> records);
// IrFrame is about 2 MB, so whole recordings are held one allocation per frame.
Result<std::vector<std::unique_ptr<IrFrame>>> read_all_ir_frames(const std::filesystem::path& path);
Status write_ir_frames(const std::filesystem::path& path, std::span<const std::unique_ptr<IrFrame>> frames);

}  // namespace sparseface
