#include "capture/ir_recording.h"

#include <utility>

namespace sparseface {

Result<IrRecordingWriter> IrRecordingWriter::create(const std::filesystem::path& path) {
  Result<DatasetWriter> writer = DatasetWriter::create(path, DatasetKind::kIrFrames);
  if (!writer) return writer.error();
  return IrRecordingWriter(std::move(writer).value());
}

ReplaySource::ReplaySource(std::filesystem::path path, bool loop, DatasetReader reader)
    : path_(std::move(path)), name_("replay " + path_.string()), loop_(loop), reader_(std::move(reader)) {}

Result<std::unique_ptr<ReplaySource>> ReplaySource::open(const std::filesystem::path& recording, bool loop) {
  Result<DatasetReader> opened = DatasetReader::open(recording);
  if (!opened) return opened.error();
  if (opened->kind() != DatasetKind::kIrFrames) {
    return Error{ErrorCode::kInvalidArgument, recording.string() + ": not a recording: the file holds " +
                                                  to_string(opened->kind()) + ", not " +
                                                  to_string(DatasetKind::kIrFrames)};
  }
  return std::unique_ptr<ReplaySource>(new ReplaySource(recording, loop, std::move(opened).value()));
}

Result<bool> ReplaySource::next(IrFrame& frame) {
  if (failure_) return *failure_;
  if (ended_) return false;
  Result<bool> more = reader_->next(frame);
  if (!more) return more.error();
  if (!*more) {
    // The pass ended cleanly: the trailer checked out.
    ++passes_;
    if (!loop_ || in_pass_ == 0) {
      ended_ = true;
      return false;
    }
    in_pass_ = 0;
    Result<DatasetReader> reopened = DatasetReader::open(path_);
    if (!reopened) return *(failure_ = reopened.error());
    if (reopened->kind() != DatasetKind::kIrFrames) {
      return *(failure_ = Error{ErrorCode::kCorrupt, path_.string() + ": the recording changed kind to " +
                                                         to_string(reopened->kind()) + " while being replayed"});
    }
    reader_.emplace(std::move(reopened).value());
    more = reader_->next(frame);
    if (!more) return more.error();
    if (!*more) {
      // Replaced by an empty recording in the meantime.
      ended_ = true;
      return false;
    }
  }
  ++in_pass_;
  ++delivered_;
  return true;
}

}  // namespace sparseface
