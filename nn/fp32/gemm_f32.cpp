#include "nn/fp32/gemm_f32.h"

#include <algorithm>
#include <cstring>

namespace sparseface::nn {
namespace {

// GCC vector extensions: one source for every target; the x86 build makes
// an AVX2+FMA clone beside the baseline one and picks at load (ifunc).
typedef float v8f __attribute__((vector_size(32)));

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SPARSEFACE_GEMM_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define SPARSEFACE_GEMM_CLONES
#endif

SPARSEFACE_GEMM_CLONES
void gemm_panels(const float* a, std::size_t lda, std::size_t m, std::size_t k, const float* panels, const float* bias,
                 std::size_t n, bool relu, float* c, std::size_t ldc) {
  const std::size_t panel_count = (n + kGemmPanel - 1) / kGemmPanel;
  for (std::size_t p = 0; p < panel_count; ++p) {
    const float* bp = panels + p * k * kGemmPanel;
    const std::size_t col = p * kGemmPanel;
    const std::size_t cols = std::min(kGemmPanel, n - col);
    v8f bias_lo, bias_hi;
    std::memcpy(&bias_lo, bias + col, sizeof(v8f));
    std::memcpy(&bias_hi, bias + col + 8, sizeof(v8f));
    for (std::size_t r0 = 0; r0 < m; r0 += kGemmRows) {
      const std::size_t rows = std::min(kGemmRows, m - r0);
      // Rows past m repeat the last row: computed, never stored.
      const float* ar[kGemmRows];
      for (std::size_t r = 0; r < kGemmRows; ++r) ar[r] = a + (r0 + std::min(r, rows - 1)) * lda;
      v8f acc_lo[kGemmRows], acc_hi[kGemmRows];
      for (std::size_t r = 0; r < kGemmRows; ++r) {
        acc_lo[r] = bias_lo;
        acc_hi[r] = bias_hi;
      }
      for (std::size_t kk = 0; kk < k; ++kk) {
        v8f b_lo, b_hi;
        std::memcpy(&b_lo, bp + kk * kGemmPanel, sizeof(v8f));
        std::memcpy(&b_hi, bp + kk * kGemmPanel + 8, sizeof(v8f));
        for (std::size_t r = 0; r < kGemmRows; ++r) {
          const float av = ar[r][kk];
          acc_lo[r] += b_lo * av;
          acc_hi[r] += b_hi * av;
        }
      }
      for (std::size_t r = 0; r < rows; ++r) {
        if (relu) {
          const v8f zero = {};
          acc_lo[r] = acc_lo[r] > zero ? acc_lo[r] : zero;
          acc_hi[r] = acc_hi[r] > zero ? acc_hi[r] : zero;
        }
        float* out = c + (r0 + r) * ldc + col;
        if (cols == kGemmPanel) {
          std::memcpy(out, &acc_lo[r], sizeof(v8f));
          std::memcpy(out + 8, &acc_hi[r], sizeof(v8f));
        } else {
          float tile[kGemmPanel];
          std::memcpy(tile, &acc_lo[r], sizeof(v8f));
          std::memcpy(tile + 8, &acc_hi[r], sizeof(v8f));
          std::memcpy(out, tile, cols * sizeof(float));
        }
      }
    }
  }
}

}  // namespace

PackedGemmB pack_gemm_b(std::span<const float> weights_ok, std::span<const float> bias, std::size_t out,
                        std::size_t k) {
  PackedGemmB b;
  b.k = k;
  b.n = out;
  const std::size_t panel_count = (out + kGemmPanel - 1) / kGemmPanel;
  b.panels.assign(panel_count * k * kGemmPanel, 0.0f);
  b.bias.assign(panel_count * kGemmPanel, 0.0f);
  for (std::size_t o = 0; o < out; ++o) {
    const std::size_t p = o / kGemmPanel, j = o % kGemmPanel;
    for (std::size_t kk = 0; kk < k; ++kk) b.panels[(p * k + kk) * kGemmPanel + j] = weights_ok[o * k + kk];
    b.bias[o] = bias[o];
  }
  return b;
}

void gemm_f32(const float* a, std::size_t lda, std::size_t m, const PackedGemmB& b, bool relu, float* c,
              std::size_t ldc) {
  if (m == 0 || b.n == 0) return;
  gemm_panels(a, lda, m, b.k, b.panels.data(), b.bias.data(), b.n, relu, c, ldc);
}

}  // namespace sparseface::nn
