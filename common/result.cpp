#include "common/result.h"

namespace sparseface {

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::kIo: return "i/o error";
    case ErrorCode::kTruncated: return "truncated";
    case ErrorCode::kCorrupt: return "corrupt";
    case ErrorCode::kVersion: return "unsupported version";
    case ErrorCode::kInvalidArgument: return "invalid argument";
    case ErrorCode::kOutOfRange: return "out of range";
  }
  return "unknown error";
}

}  // namespace sparseface
