// The byte layout of dataset files (FORMAT.md), shared by the writer and the
// reader so that the two cannot drift apart. Internal to io/.
#pragma once

#include <zlib.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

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

inline std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths; feed in pieces so no size is ever truncated.
  constexpr std::size_t kPiece = 1u << 30;
  for (std::size_t at = 0; at < bytes.size(); at += kPiece) {
    const std::size_t n = bytes.size() - at < kPiece ? bytes.size() - at : kPiece;
    crc = crc32(crc, bytes.data() + at, static_cast<uInt>(n));
  }
  return static_cast<std::uint32_t>(crc);
}

}  // namespace sparseface::io_detail
