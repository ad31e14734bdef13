// Record payloads of dataset files (FORMAT.md, "Payloads"): the fields of
// SequenceRecord and PairRecord one by one, little-endian, frames cut down
// to their `count` points; IR frames as their header fields and the pixels
// in use. Framing, checksums and file context are the writer's and reader's
// job. Internal to io/.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "frames/ir_frame.h"
#include "common/result.h"
#include "io/records.h"

namespace sparseface::io_detail {

// Check the record first (sealed, valid frames; finite poses; one pose per
// frame) and append its payload to `out` only if it passes, so a rejected
// record leaves `out` as it was. Errors are kInvalidArgument.
Status encode_sequence(const SequenceRecord& record, std::vector<std::uint8_t>& out);
Status encode_pair(const PairRecord& record, std::vector<std::uint8_t>& out);
// The frame must pass check(frame, true) (frames/ir_frame.h).
Status encode_ir_frame(const IrFrame& frame, std::vector<std::uint8_t>& out);

// Decode a payload whose checksum has already been verified, so anything
// wrong in it means a bad writer or a forged file: kCorrupt, with the payload
// byte offset in the message. Frames are rebuilt and sealed.
Status decode_sequence(std::span<const std::uint8_t> payload, SequenceRecord& out);
Status decode_pair(std::span<const std::uint8_t> payload, PairRecord& out);
// Sets version and valid = 1 and zeroes the pixels past width * height.
Status decode_ir_frame(std::span<const std::uint8_t> payload, IrFrame& out);

}  // namespace sparseface::io_detail
