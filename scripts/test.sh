#!/usr/bin/env bash
# Sets everything up and runs the tests: installs the Debian packages,
# configures, builds and runs CTest (GoogleTest suites and the Python
# bindings' pytest suite).
#
#   scripts/test.sh              release build (build/release)
#   scripts/test.sh --sanitize   debug build with ASan + UBSan (build/debug-asan)
#
# Warnings are errors when CI=true, and a missing baseline (Open3D, oneDNN,
# OpenCV stereo) fails the configure step. Exit code: CTest's (0 = all passed).
set -euo pipefail
cd "$(dirname "$0")/.."

preset=release
for arg in "$@"; do
  case "$arg" in
    --sanitize) preset=debug-asan ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "test.sh: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

scripts/bootstrap.sh
werror=OFF
require_baselines=OFF
if [ "${CI:-}" = true ]; then
  werror=ON
  require_baselines=ON  # a baseline CI is meant to run may not go missing silently
fi
jobs=$(nproc)
cmake --preset "$preset" -DSPARSEFACE_WERROR="$werror" -DSPARSEFACE_REQUIRE_BASELINES="$require_baselines" >/dev/null
cmake --build --preset "$preset" -j "$jobs"
ctest --preset "$preset" -j "$jobs" --timeout 900
