// Internal: the per-Isa elementwise and pooling kernels behind
// elementwise.h's dispatchers. Only those built into this binary exist.
#pragma once

#include <cstddef>
#include <cstdint>

#include "nn/kernels/elementwise.h"

namespace sparseface {

void add_u8_scalar(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                   std::size_t count);
void add_u8_avx512_vnni(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b,
                        std::uint8_t* out, std::size_t count);
// avx2/: plain AVX2, shared by Isa::avx2_madd and Isa::avx2_vnni.
void add_u8_avx2(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                 std::size_t count);
// Test hook: the AVX2 add's first-input term, MBQM((q - zp_a) << 20,
// a_multiplier) for an a_multiplier without left shift, for count (a
// multiple of 8) bytes. Its rounding differences of one would rarely reach
// an output byte (the sum has 20 bits of headroom), so tests check it here.
void add_input_side_avx2(const AddParams& p, const std::uint8_t* q, std::int32_t* out, std::size_t count);
void add_u8_neon_dot(const AddParams& p, const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                     std::size_t count);

void quantize_u8_scalar(float inverse_scale, float zero_point, const float* in, std::uint8_t* out,
                        std::size_t count);
void quantize_u8_avx2(float inverse_scale, float zero_point, const float* in, std::uint8_t* out,
                      std::size_t count);

void interleave_u8_scalar(const std::uint8_t* planar, std::size_t pixels, std::size_t channels, std::uint8_t* hwc);
// Six planes (DRNet's input) with SSSE3 byte shuffles; pixels at least 17.
void interleave6_u8_avx2(const std::uint8_t* planar, std::size_t pixels, std::uint8_t* hwc);

void maxpool_u8_scalar(const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);
void global_avgpool_u8_scalar(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out);
// avx2/: 32 channels a step, for every x86 SIMD path.
void maxpool_u8_avx2(const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);
void global_avgpool_u8_avx2(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out);
void maxpool_u8_neon_dot(const PoolShape& shape, const std::uint8_t* in, std::uint8_t* out);
void global_avgpool_u8_neon_dot(const AvgPoolParams& p, const std::uint8_t* in, std::uint8_t* out);

// One channel's output from its sum of pixels bytes, equal to the scalar
// kernel's 128-bit quotient but with a 64-bit division: the SIMD kernels'
// finishing step. Out of line in the baseline-built elementwise.cpp, so that
// no ISA's -m flags reach the scalar path through a shared inline copy.
std::uint8_t global_avgpool_round(const AvgPoolParams& p, std::int32_t sum);

}  // namespace sparseface
