// FrameSource: where IR frames come from, one at a time, whatever produces
// them (a camera driver, the structured-light simulator, a recording being
// replayed). The pipeline pulls; a source never paces itself unless it says so.
#pragma once

#include "frames/ir_frame.h"
#include "common/result.h"

namespace sparseface {

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // A short name for logs and error messages (e.g. "replay <file>").
  virtual const char* name() const = 0;

  // Fills `frame` with the next frame: true when one was delivered, false at
  // the end of a finite source (and on every later call). Errors are values;
  // after an error `frame` is unspecified. The frame is caller-owned (about
  // 2 MB: keep it on the heap), so a source can fill it in place.
  virtual Result<bool> next(IrFrame& frame) = 0;
};

}  // namespace sparseface
