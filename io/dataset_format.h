// The byte layout of dataset files (FORMAT.md), shared by the writer and the
// reader so that the two cannot drift apart. Internal to io/.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "common/crc32.h"

namespace sparseface::io_detail {

inline constexpr std::array<std::uint8_t, 8> kFileMagic = {'S', 'P', 'F', 'D', 'A', 'T', 'A', '\0'};
inline constexpr std::array<std::uint8_t, 8> kTrailerMagic = {'S', 'P', 'F', 'E', 'N', 'D', '\0', '\0'};
inline constexpr std::uint32_t kFormatVersion = 1;

// magic[8], version u32, kind u32, crc u32 (of the 16 bytes before it).
inline constexpr std::size_t kHeaderBytes = 20;
inline constexpr std::size_t kHeaderCrcOffset = 16;

// Every record, and the trailer, opens with length u32 + crc32(length) u32:
// the length gets its own check so that a damaged length reads as corrupt
// instead of sending the reader past the end of the file (which would look
// like truncation).
inline constexpr std::size_t kFrameHeaderBytes = 8;
inline constexpr std::size_t kPayloadCrcBytes = 4;
// A length no record can have: marks the trailer.
inline constexpr std::uint32_t kEndMarker = 0xFFFFFFFFu;
// After the end marker and its crc: magic[8], record count u64, crc u32 (of
// the 24 trailer bytes before it, end marker included).
inline constexpr std::size_t kTrailerBytes = kFrameHeaderBytes + 8 + 8 + 4;

// Bounds a reader's allocation for a record whatever a file claims, and
// keeps every length far below kEndMarker. A pair is about 115 KB at full
// capacity; 256 MiB allows sequences of more than 4,000 full frames.
inline constexpr std::uint32_t kMaxPayloadBytes = 256u << 20;

}  // namespace sparseface::io_detail
