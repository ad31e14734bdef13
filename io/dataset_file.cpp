// The whole-file conveniences over DatasetWriter and DatasetReader.
#include "io/dataset_file.h"

#include <utility>

namespace sparseface {
namespace {

template <typename Record>
Result<std::vector<Record>> read_all(const std::filesystem::path& path) {
  Result<DatasetReader> opened = DatasetReader::open(path);
  if (!opened) return opened.error();
  DatasetReader reader = std::move(opened).value();
  std::vector<Record> records;
  for (;;) {
    Record record;
    Result<bool> more = reader.next(record);
    if (!more) return more.error();
    if (!*more) return records;
    records.push_back(std::move(record));
  }
}

template <typename Record>
Status write_all(const std::filesystem::path& path, DatasetKind kind, std::span<const Record> records) {
  Result<DatasetWriter> created = DatasetWriter::create(path, kind);
  if (!created) return created.error();
  DatasetWriter writer = std::move(created).value();
  for (const Record& record : records) {
    if (Status s = writer.append(record); !s) return s;
  }
  return writer.close();
}

}  // namespace

const char* to_string(DatasetKind kind) {
  switch (kind) {
    case DatasetKind::kSequences: return "sequences";
    case DatasetKind::kPairs: return "pairs";
    case DatasetKind::kIrFrames: return "IR frames";
  }
  return "unknown records";
}

Result<std::vector<SequenceRecord>> read_all_sequences(const std::filesystem::path& path) {
  return read_all<SequenceRecord>(path);
}

Result<std::vector<PairRecord>> read_all_pairs(const std::filesystem::path& path) { return read_all<PairRecord>(path); }

Result<std::vector<std::unique_ptr<IrFrame>>> read_all_ir_frames(const std::filesystem::path& path) {
  Result<DatasetReader> opened = DatasetReader::open(path);
  if (!opened) return opened.error();
  DatasetReader reader = std::move(opened).value();
  std::vector<std::unique_ptr<IrFrame>> frames;
  for (;;) {
    // No value-initialisation: next() writes every byte of the frame.
    auto frame = std::make_unique_for_overwrite<IrFrame>();
    Result<bool> more = reader.next(*frame);
    if (!more) return more.error();
    if (!*more) return frames;
    frames.push_back(std::move(frame));
  }
}

Status write_sequences(const std::filesystem::path& path, std::span<const SequenceRecord> records) {
  return write_all(path, DatasetKind::kSequences, records);
}

Status write_pairs(const std::filesystem::path& path, std::span<const PairRecord> records) {
  return write_all(path, DatasetKind::kPairs, records);
}

Status write_ir_frames(const std::filesystem::path& path, std::span<const std::unique_ptr<IrFrame>> frames) {
  Result<DatasetWriter> created = DatasetWriter::create(path, DatasetKind::kIrFrames);
  if (!created) return created.error();
  DatasetWriter writer = std::move(created).value();
  for (const std::unique_ptr<IrFrame>& frame : frames) {
    if (!frame) return Error{ErrorCode::kInvalidArgument, path.string() + ": a null frame"};
    if (Status s = writer.append(*frame); !s) return s;
  }
  return writer.close();
}

}  // namespace sparseface
