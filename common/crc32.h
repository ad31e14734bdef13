// CRC-32 (zlib's, the polynomial of PNG and gzip) over bytes, whole or in
// pieces: the checksum of every format and frame type the project defines.
#pragma once

#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <span>

namespace sparseface::bytes {

// Accumulates a CRC over pieces added in order.
class Crc32 {
 public:
  void add(const void* data, std::size_t n) {
    // zlib takes uInt lengths; feed in pieces so no size is ever truncated.
    constexpr std::size_t kPiece = 1u << 30;
    const auto* p = static_cast<const Bytef*>(data);
    for (std::size_t at = 0; at < n; at += kPiece) {
      const std::size_t len = n - at < kPiece ? n - at : kPiece;
      crc_ = crc32(crc_, p + at, static_cast<uInt>(len));
    }
  }
  std::uint32_t value() const { return static_cast<std::uint32_t>(crc_); }

 private:
  uLong crc_ = crc32(0L, Z_NULL, 0);
};

inline std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
  Crc32 crc;
  crc.add(bytes.data(), bytes.size());
  return crc.value();
}

}  // namespace sparseface::bytes
