// Residual add eight bytes at a time, equal to add_u8_scalar (the
// arithmetic: add_neon.h); the tail goes through a small stack buffer.
#include <arm_neon.h>

#include <cstring>

#include "nn/kernels/elementwise_kernels.h"
#include "nn/kernels/neon_dot/add_neon.h"

namespace sparseface {
namespace {

using neon::AddLanes;

inline int32x4_t add4(int32x4_t qa, int32x4_t qb, const AddLanes& l) { return neon::add_codes(qa, qb, l); }

inline void add8(const std::uint8_t* pa, const std::uint8_t* pb, std::uint8_t* po, const AddLanes& l) {
  const uint16x8_t a = vmovl_u8(vld1_u8(pa)), b = vmovl_u8(vld1_u8(pb));
  const int32x4_t lo =
      add4(vreinterpretq_s32_u32(vmovl_u16(vget_low_u16(a))), vreinterpretq_s32_u32(vmovl_u16(vget_low_u16(b))), l);
  const int32x4_t hi =
      add4(vreinterpretq_s32_u32(vmovl_u16(vget_high_u16(a))), vreinterpretq_s32_u32(vmovl_u16(vget_high_u16(b))), l);
  vst1_u8(po, vqmovun_s16(vcombine_s16(vqmovn_s32(lo), vqmovn_s32(hi))));
}

}  // namespace

void add_u8_neon_dot(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                     std::size_t count) {
  const AddLanes l = neon::make_add_lanes(p);
  std::size_t i = 0;
  for (; i + 8 <= count; i += 8) add8(a + i, b + i, out + i, l);
  if (i < count) {
    std::uint8_t ta[8] = {}, tb[8] = {}, to[8];
    std::memcpy(ta, a + i, count - i);
    std::memcpy(tb, b + i, count - i);
    add8(ta, tb, to, l);
    std::memcpy(out + i, to, count - i);
  }
}

}  // namespace sparseface
