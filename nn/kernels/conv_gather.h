// im2col for the int8 convolution kernels: one output pixel's patch (the
// reduction order kh, kw, ic) gathered into a row, for the stems whose in_c
// is not a multiple of the dot-product group. Plain C++ (memcpy and memset),
// shared by the ISA folders; it has internal linkage so that each kernel file
// compiles its own copy with its own -m flags (one inline definition linked
// from an AVX-512 file into an SSE2 caller would be an illegal instruction).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "nn/kernels/conv.h"

namespace sparseface {
namespace {

// A patch is assembled from short runs of a size known only at run time (a
// kernel row of 21-42 bytes, a tap of in_c bytes at the edges, the k tail),
// and memcpy / memset with a variable size are libc calls, a large share of
// a 7 x 7 stem's time under perf (a call in the tile loop also keeps the
// accumulators in memory). These move 16 bytes
// at a time with the last move overlapping the one before it, and shorter
// runs as two overlapping moves of 8, 4, 2 or 1 byte (a plain byte loop
// would be turned back into a call by GCC's loop-to-memcpy pass).
inline void copy_short(std::uint8_t* dst, const std::uint8_t* src, std::size_t n) {
  if (n >= 8) {
    std::memcpy(dst, src, 8);
    std::memcpy(dst + n - 8, src + n - 8, 8);
  } else if (n >= 4) {
    std::memcpy(dst, src, 4);
    std::memcpy(dst + n - 4, src + n - 4, 4);
  } else if (n >= 2) {
    std::memcpy(dst, src, 2);
    std::memcpy(dst + n - 2, src + n - 2, 2);
  } else if (n == 1) {
    *dst = *src;
  }
}

inline void copy_run(std::uint8_t* dst, const std::uint8_t* src, std::size_t n) {
  if (n < 16) {
    copy_short(dst, src, n);
    return;
  }
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) std::memcpy(dst + i, src + i, 16);
  if (i < n) std::memcpy(dst + n - 16, src + n - 16, 16);
}

inline void fill_run(std::uint8_t* dst, std::uint8_t value, std::size_t n) {
  std::uint8_t pattern[16];
  std::memset(pattern, value, sizeof pattern);
  if (n < 16) {
    copy_short(dst, pattern, n);
    return;
  }
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) std::memcpy(dst + i, pattern, 16);
  if (i < n) std::memcpy(dst + n - 16, pattern, 16);
}

// Gathers one output pixel's patch (k order kh, kw, ic) into row, padded
// taps and the k tail as zp_in. A kernel row lying wholly inside the input
// is one copy (dilation 1), which is the common case.
void gather_patch(const ConvShape& s, const std::uint8_t* in, int oh, int ow, std::uint8_t zp, int k_padded,
                  std::uint8_t* row) {
  std::uint8_t* r = row;
  const std::size_t c = std::size_t(s.in_c);
  const int iw0 = ow * s.stride_w - s.pad_left;
  const bool row_inside = s.dilation_w == 1 && iw0 >= 0 && iw0 + s.kernel_w <= s.in_w;
  for (int kh = 0; kh < s.kernel_h; ++kh) {
    const int ih = oh * s.stride_h - s.pad_top + kh * s.dilation_h;
    const std::size_t run = std::size_t(s.kernel_w) * c;
    if (ih < 0 || ih >= s.in_h) {
      fill_run(r, zp, run);
    } else if (row_inside) {
      copy_run(r, in + (std::size_t(ih) * s.in_w + iw0) * c, run);
    } else {
      for (int kw = 0; kw < s.kernel_w; ++kw) {
        const int iw = iw0 + kw * s.dilation_w;
        if (iw >= 0 && iw < s.in_w)
          copy_run(r + kw * c, in + (std::size_t(ih) * s.in_w + iw) * c, c);
        else
          fill_run(r + kw * c, zp, c);
      }
    }
    r += run;
  }
  fill_run(r, zp, std::size_t(row + k_padded - r));
}

}  // namespace
}  // namespace sparseface
