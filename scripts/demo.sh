#!/usr/bin/env bash
# Sets everything up and runs the main job on its built-in default: until the
# unlock daemon exists, `sparseface demo` (a few synthetic identities written
# as PLY and PNG under out/demo). Extra arguments go to `sparseface demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h|--help) sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac

scripts/bootstrap.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target sparseface
exec build/release/apps/sparseface demo "$@"
