#!/usr/bin/env bash
# Checks that every C++ file git tracks is formatted as .clang-format says
# (clang-format --dry-run -Werror). Exit code 0 when clean, 1 otherwise,
# with clang-format's diagnostics naming the files.
#
#   scripts/check_format.sh          check
#   scripts/check_format.sh --fix    format the files in place
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check_format: clang-format missing (scripts/bootstrap.sh installs it)" >&2; exit 2; }
mode=(--dry-run -Werror)
case "${1:-}" in
  --fix) mode=(-i) ;;
  -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
  "") ;;
  *) echo "check_format: unknown option '$1' (try --help)" >&2; exit 2 ;;
esac
mapfile -t files < <(git ls-files '*.h' '*.cpp' '*.hpp' '*.cc')
if clang-format "${mode[@]}" "${files[@]}"; then
  [ "${mode[0]}" = -i ] || echo "check_format: ${#files[@]} files clean"
else
  echo "check_format: run scripts/check_format.sh --fix" >&2
  exit 1
fi
