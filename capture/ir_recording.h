// IR recordings (a dataset file of IR frames, io/FORMAT.md, kind 3), their
// writer and their reader side by side. IrRecordingWriter writes frames as a
// source delivers them; ReplaySource gives them back bit for bit, in file
// order, as fast as they are asked for. With `loop` the recording starts
// again after its last frame, so the sequence numbers and timestamps repeat;
// passes() tells the passes apart.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "capture/frame_source.h"
#include "io/dataset_file.h"

namespace sparseface {

class IrRecordingWriter {
 public:
  // Creates "<path>.partial"; close() renames it to <path>, so a recording
  // cut short never looks complete.
  static Result<IrRecordingWriter> create(const std::filesystem::path& path);

  // A frame must pass check(frame, true) (frames/ir_frame.h); one that does
  // not is refused with the reason and nothing is written.
  Status append(const IrFrame& frame) { return writer_.append(frame); }
  Status close() { return writer_.close(); }
  std::uint64_t frames_written() const { return writer_.records_written(); }

 private:
  explicit IrRecordingWriter(DatasetWriter writer) : writer_(std::move(writer)) {}
  DatasetWriter writer_;
};

class ReplaySource : public FrameSource {
 public:
  // Opens the recording and checks its header: a file that is not a dataset
  // file, of another version, or of another kind than IR frames is an error
  // naming the file. Damage further in is found (and reported) by next().
  static Result<std::unique_ptr<ReplaySource>> open(const std::filesystem::path& recording, bool loop = false);

  const char* name() const override { return name_.c_str(); }

  // Every frame is checked as the reader checks it (record checksums, sizes
  // within capacity, pixels within the bit depth) and the file's end only
  // counts once its trailer is verified, on every pass. Errors name the file
  // and the record. A looping source over an empty recording ends (false)
  // rather than spin.
  Result<bool> next(IrFrame& frame) override;

  const std::filesystem::path& path() const { return path_; }
  bool loop() const { return loop_; }
  // Frames delivered so far, over all passes.
  std::uint64_t frames_delivered() const { return delivered_; }
  // Completed passes over the recording (wraps, in loop mode).
  std::uint64_t passes() const { return passes_; }

 private:
  ReplaySource(std::filesystem::path path, bool loop, DatasetReader reader);

  std::filesystem::path path_;
  std::string name_;
  bool loop_;
  std::optional<DatasetReader> reader_;  // reopened for each pass
  std::uint64_t delivered_ = 0;
  std::uint64_t passes_ = 0;
  std::uint64_t in_pass_ = 0;  // frames delivered in the current pass
  bool ended_ = false;
  std::optional<Error> failure_;  // sticky, like the reader's own errors
};

}  // namespace sparseface
