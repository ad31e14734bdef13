#include "nn/kernels/isa.h"

#include <cstdlib>
#include <string>
#include <vector>

#if defined(__x86_64__)
#include <cpuid.h>
#elif defined(__aarch64__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

namespace sparseface {
namespace {

#if defined(__x86_64__)
struct X86Features {
  bool avx2 = false;
  bool avx2_vnni = false;
  bool avx512_vnni = false;
};

std::uint64_t xgetbv0() {
  std::uint32_t eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (std::uint64_t{edx} << 32) | eax;
}

X86Features x86_features() {
  X86Features f;
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (__get_cpuid_max(0, nullptr) < 7) return f;
  __cpuid_count(1, 0, eax, ebx, ecx, edx);
  const bool osxsave = (ecx >> 27) & 1;
  const bool fma = (ecx >> 12) & 1;  // the AVX2 files are built with -mfma too
  if (!osxsave) return f;
  // The OS must save the registers too: ymm (XCR0 bits 1-2) and, for
  // AVX-512, the opmask and upper zmm state (bits 5-7).
  const std::uint64_t xcr0 = xgetbv0();
  const bool os_ymm = (xcr0 & 0x6) == 0x6;
  const bool os_zmm = os_ymm && (xcr0 & 0xe0) == 0xe0;
  __cpuid_count(7, 0, eax, ebx, ecx, edx);
  const bool avx2 = (ebx >> 5) & 1;
  const bool avx512f = (ebx >> 16) & 1;
  const bool avx512bw = (ebx >> 30) & 1;
  const bool avx512vl = (ebx >> 31) & 1;
  const bool avx512vnni = (ecx >> 11) & 1;
  const unsigned max_subleaf = eax;
  bool avxvnni = false;
  if (max_subleaf >= 1) {
    __cpuid_count(7, 1, eax, ebx, ecx, edx);
    avxvnni = (eax >> 4) & 1;
  }
  f.avx2 = os_ymm && avx2 && fma;
  f.avx2_vnni = os_ymm && avx2 && avxvnni;
  f.avx512_vnni = os_zmm && avx512f && avx512bw && avx512vl && avx512vnni;
  return f;
}
#endif

std::vector<Isa> find_available() {
  std::vector<Isa> isas{Isa::scalar};
#if defined(__x86_64__)
  const X86Features f = x86_features();
  // Slowest first: detect_isa() takes the last.
#if defined(SPARSEFACE_NN_HAVE_AVX2_MADD)
  if (f.avx2) isas.push_back(Isa::avx2_madd);
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX2_VNNI)
  if (f.avx2_vnni) isas.push_back(Isa::avx2_vnni);
#endif
#if defined(SPARSEFACE_NN_HAVE_AVX512_VNNI)
  if (f.avx512_vnni) isas.push_back(Isa::avx512_vnni);
#endif
  (void)f;
#elif defined(__aarch64__) && defined(SPARSEFACE_NN_HAVE_NEON_DOT)
  if (getauxval(AT_HWCAP) & HWCAP_ASIMDDP) isas.push_back(Isa::neon_dot);
#endif
  return isas;
}

}  // namespace

const char* to_string(Isa isa) {
  switch (isa) {
    case Isa::scalar: return "scalar";
    case Isa::avx2_madd: return "avx2-madd";
    case Isa::avx2_vnni: return "avx2";
    case Isa::avx512_vnni: return "avx512";
    case Isa::neon_dot: return "neon";
  }
  return "unknown";
}

Result<Isa> parse_isa(std::string_view name) {
  for (Isa isa : {Isa::scalar, Isa::avx2_madd, Isa::avx2_vnni, Isa::avx512_vnni, Isa::neon_dot}) {
    if (name == to_string(isa)) return isa;
  }
  return Error{ErrorCode::kInvalidArgument,
               "unknown int8 kernel path '" + std::string(name) + "' (scalar, avx2-madd, avx2, avx512, neon)"};
}

std::span<const Isa> available_isas() {
  static const std::vector<Isa> isas = find_available();
  return isas;
}

bool isa_available(Isa isa) {
  for (Isa a : available_isas()) {
    if (a == isa) return true;
  }
  return false;
}

bool isa_built(Isa isa) {
  switch (isa) {
    case Isa::scalar: return true;
    case Isa::avx2_madd:
#if defined(SPARSEFACE_NN_HAVE_AVX2_MADD)
      return true;
#else
      return false;
#endif
    case Isa::avx2_vnni:
#if defined(SPARSEFACE_NN_HAVE_AVX2_VNNI)
      return true;
#else
      return false;
#endif
    case Isa::avx512_vnni:
#if defined(SPARSEFACE_NN_HAVE_AVX512_VNNI)
      return true;
#else
      return false;
#endif
    case Isa::neon_dot:
#if defined(SPARSEFACE_NN_HAVE_NEON_DOT)
      return true;
#else
      return false;
#endif
  }
  return false;
}

Isa detect_isa() { return available_isas().back(); }

Result<Isa> isa_from_environment() {
  const char* forced = std::getenv("SPARSEFACE_NN_ISA");
  if (forced == nullptr || *forced == '\0') return detect_isa();
  Result<Isa> isa = parse_isa(forced);
  if (!isa) return Error{isa.error().code, "SPARSEFACE_NN_ISA: " + isa.error().message};
  if (!isa_available(*isa)) {
    return Error{ErrorCode::kInvalidArgument,
                 std::string("SPARSEFACE_NN_ISA=") + forced +
                     ": this path is not available on this CPU or not built into this binary"};
  }
  return *isa;
}

}  // namespace sparseface
