// Which instruction set the int8 kernels run on. Chosen once at load from
// the CPU's features (CPUID / getauxval); SPARSEFACE_NN_ISA forces one path so
// that each can be tested and benchmarked on its own. Weights are packed for
// one Isa; nothing on the hot path looks at the CPU again.
#pragma once

#include <span>
#include <string_view>

#include "common/result.h"

namespace sparseface {

enum class Isa {
  scalar,       // the reference: plain C++, every other path equals it bit for bit
  avx2_madd,    // AVX2 alone (ymm vpmaddwd on u8 and s8 widened to s16): Zen 2/3, Intel before Ice Lake
  avx2_vnni,    // AVX2 + AVX-VNNI (ymm vpdpbusd)
  avx512_vnni,  // AVX-512 F/BW/VL + VNNI (zmm vpdpbusd)
  neon_dot,     // Armv8.2-A NEON with the dot-product extension (sdot)
};

// "scalar", "avx2-madd", "avx2", "avx512", "neon": the names SPARSEFACE_NN_ISA
// takes ("avx2" is the AVX-VNNI path, as before avx2-madd existed).
const char* to_string(Isa isa);
Result<Isa> parse_isa(std::string_view name);

// Paths both compiled into this build and supported by this CPU (and OS),
// slowest first; always starts with Isa::scalar.
std::span<const Isa> available_isas();
bool isa_available(Isa isa);

// Whether this binary holds the path's kernels at all (whatever the CPU).
bool isa_built(Isa isa);

// The fastest available path, from the CPU's features only.
Isa detect_isa();

// SPARSEFACE_NN_ISA if set (an unknown or unavailable name is an error, never
// a silent fallback), else detect_isa(). The runtime calls this once at load.
Result<Isa> isa_from_environment();

}  // namespace sparseface
