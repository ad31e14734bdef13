#!/usr/bin/env bash
# Cross-builds the int8 kernels and their tests for aarch64 (Debian's
# g++-aarch64-linux-gnu) and runs them under qemu-aarch64, so the NEON
# dot-product path is tested on an x86 machine. qemu's default CPU has the
# dot-product extension, so the neon path runs (and is checked bit for bit
# against scalar); a CPU without it would skip those cases.
#
#   scripts/test_aarch64.sh [build dir, default build/aarch64] [-- gtest args]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/aarch64}
[ $# -gt 0 ] && shift
[ "${1:-}" = "--" ] && shift

for tool in aarch64-linux-gnu-g++ qemu-aarch64 cmake ninja; do
  command -v "$tool" >/dev/null || { echo "test_aarch64: $tool missing (scripts/bootstrap.sh installs it)" >&2; exit 2; }
done
[ -d /usr/src/googletest ] || { echo "test_aarch64: /usr/src/googletest missing (libgtest-dev)" >&2; exit 2; }

cmake -S cmake/aarch64_kernels -B "$build" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/aarch64.cmake" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j1 --target nn_kernels_tests
QEMU_LD_PREFIX=/usr/aarch64-linux-gnu qemu-aarch64 "$build/nn_kernels_tests" "$@"
