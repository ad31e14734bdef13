// Residual add sixty-four bytes at a time, equal to add_u8_scalar (the
// arithmetic: add_avx512.h); the tail uses masked loads and stores.
#include <immintrin.h>

#include "nn/kernels/avx512_vnni/add_avx512.h"
#include "nn/kernels/elementwise_kernels.h"

namespace sparseface {

void add_u8_avx512_vnni(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                        std::size_t count) {
  const avx512::AddLanes l = avx512::make_add_lanes(p);
  std::size_t i = 0;
  for (; i + 64 <= count; i += 64) {
    const __m512i qa = _mm512_loadu_si512(a + i);
    const __m512i qb = _mm512_loadu_si512(b + i);
    _mm512_storeu_si512(out + i, avx512::add_bytes(qa, qb, l));
  }
  if (i < count) {
    const __mmask64 mask = (std::uint64_t{1} << (count - i)) - 1;  // count - i < 64
    const __m512i qa = _mm512_maskz_loadu_epi8(mask, a + i);
    const __m512i qb = _mm512_maskz_loadu_epi8(mask, b + i);
    _mm512_mask_storeu_epi8(out + i, mask, avx512::add_bytes(qa, qb, l));
  }
}

}  // namespace sparseface
