// SPARSEFACE_X86_64_V3_CLONE: compile a hot function twice, for x86-64-v3
// (AVX2, FMA, BMI2) and for the baseline, and pick one at load time from the
// CPU's features (GCC's ifunc-based function multiversioning). The build is
// portable (no -march), so without it the compiler's auto-vectorised loops
// are SSE2 only; the speckle decoder's pixel passes gain from 256-bit vectors
// (bench/README.md, "Time per frame"). Empty on other targets (aarch64 has
// NEON in its baseline) and on compilers without target_clones. A file using
// it must be built with
// -ffp-contract=off, so that both clones round alike (no FMA in one only).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__ELF__)
#define SPARSEFACE_X86_64_V3_CLONE __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define SPARSEFACE_X86_64_V3_CLONE
#endif
