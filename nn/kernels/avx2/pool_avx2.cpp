// Max pooling and global average pooling 32 channels a step, equal to
// maxpool_u8_scalar and global_avgpool_u8_scalar. Plain AVX2, so one copy
// serves every x86 SIMD path.
//
// The scalar loops were what GCC made of them for baseline x86-64: 16-byte
// maxima behind aliasing checks, and per channel a strided column sum and a
// 128-bit division (a libgcc call), well behind oneDNN's pools in the
// network (`sparseface bench nn --layers` times both).
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {
namespace {

// The maximum over a window's taps of `channels` bytes from `first`, the
// taps `rows` x `cols` apart by `row_stride` and `channels` bytes.
inline void window_max(const std::uint8_t* first, int rows, int cols, std::size_t row_stride, std::size_t channels,
                       std::uint8_t* out) {
  std::size_t ch = 0;
  for (; ch + 32 <= channels; ch += 32) {
    __m256i m = _mm256_setzero_si256();
    for (int r = 0; r < rows; ++r) {
      const std::uint8_t* x = first + std::size_t(r) * row_stride + ch;
      for (int c = 0; c < cols; ++c) {
        m = _mm256_max_epu8(m, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x + std::size_t(c) * channels)));
      }
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + ch), m);
  }
  for (; ch + 16 <= channels; ch += 16) {
    __m128i m = _mm_setzero_si128();
    for (int r = 0; r < rows; ++r) {
      const std::uint8_t* x = first + std::size_t(r) * row_stride + ch;
      for (int c = 0; c < cols; ++c) {
        m = _mm_max_epu8(m, _mm_loadu_si128(reinterpret_cast<const __m128i*>(x + std::size_t(c) * channels)));
      }
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + ch), m);
  }
  for (; ch < channels; ++ch) {
    std::uint8_t m = 0;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        m = std::max(m, first[std::size_t(r) * row_stride + std::size_t(c) * channels + ch]);
    out[ch] = m;
  }
}

// Channel sums over all pixels, `kVectors` x 8 channels from `ch`, into sums.
template <int kVectors>
inline void column_sums(const std::uint8_t* in, int pixels, std::size_t channels, std::size_t ch, std::int32_t* sums) {
  __m256i acc[kVectors];
  for (int v = 0; v < kVectors; ++v) acc[v] = _mm256_setzero_si256();
  const std::uint8_t* x = in + ch;
  for (int i = 0; i < pixels; ++i, x += channels) {
    for (int v = 0; v < kVectors; ++v) {
      acc[v] =
          _mm256_add_epi32(acc[v], _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(x + 8 * v))));
    }
  }
  for (int v = 0; v < kVectors; ++v) _mm256_storeu_si256(reinterpret_cast<__m256i*>(sums + 8 * v), acc[v]);
}

}  // namespace

void maxpool_u8_avx2(const PoolShape& s, const std::uint8_t* in, std::uint8_t* out) {
  const std::size_t c = std::size_t(s.channels), row_stride = std::size_t(s.in_w) * c;
  // Every byte is at least 0, so starting from 0 gives the maximum over the
  // real taps.
  for_each_pool_window(s, in, out, [&](std::uint8_t* o, const std::uint8_t* first, int rows, int cols) {
    window_max(first, rows, cols, row_stride, c, o);
  });
}

void global_avgpool_u8_avx2(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out) {
  const std::size_t c = std::size_t(p.channels);
  alignas(32) std::int32_t sums[32];
  std::size_t ch = 0;
  for (; ch + 32 <= c; ch += 32) {
    column_sums<4>(in, p.pixels, c, ch, sums);
    for (int j = 0; j < 32; ++j) out[ch + j] = global_avgpool_round(p, sums[j]);
  }
  for (; ch + 8 <= c; ch += 8) {
    column_sums<1>(in, p.pixels, c, ch, sums);
    for (int j = 0; j < 8; ++j) out[ch + j] = global_avgpool_round(p, sums[j]);
  }
  for (; ch < c; ++ch) {
    std::int32_t sum = 0;
    for (int i = 0; i < p.pixels; ++i) sum += in[std::size_t(i) * c + ch];
    out[ch] = global_avgpool_round(p, sum);
  }
}

}  // namespace sparseface
