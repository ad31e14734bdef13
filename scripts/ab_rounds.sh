#!/usr/bin/env bash
# Interleaved A/B rounds of two (or more) builds of a Google Benchmark
# program, for a VM whose speed drifts by tens of percent within minutes: each
# round runs every binary once, in turn, pinned to one core, and the summary
# gives each benchmark's figure per round and its best (smallest) over the
# rounds. Compare binaries by their best, or round by round; never one run of
# A against a later run of B.
#
# The figure is the counter cpu_p50_us (and cpu_p99_us) where the benchmark
# reports one (capture_bench's BM_DecodeFrames), else its CPU time.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: scripts/ab_rounds.sh [--rounds N] [--core C] [--min-time S] FILTER BINARY [BINARY ...]

  FILTER        --benchmark_filter regex, e.g. 'BM_DecodeFrames/(250|300)'
  BINARY        benchmark executables: builds of two commits side by side
  --rounds N    rounds (default 6)
  --core C      core to pin to with taskset (default 0)
  --min-time S  --benchmark_min_time per benchmark (default 0.4)

Example (the speckle decoder before and after a change):
  git worktree add --detach /tmp/before <commit>^
  (cd /tmp/before && cmake --preset release && cmake --build --preset release --target capture_bench)
  scripts/ab_rounds.sh 'BM_DecodeFrames' /tmp/before/build/release/bench/capture_bench build/release/bench/capture_bench
Exit status: 0, or 2 for bad arguments.
EOF
}

rounds=6 core=0 min_time=0.4
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    --rounds | --core | --min-time)
      [[ $# -ge 2 ]] || { echo "ab_rounds.sh: $1 needs a value" >&2; exit 2; }
      case "$1" in --rounds) rounds="$2" ;; --core) core="$2" ;; --min-time) min_time="$2" ;; esac
      shift 2 ;;
    -*) echo "ab_rounds.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) break ;;
  esac
done
if [[ $# -lt 2 ]]; then usage >&2; exit 2; fi
filter="$1"; shift
for b in "$@"; do
  [[ -x "$b" ]] || { echo "ab_rounds.sh: $b is not an executable" >&2; exit 2; }
done

results=$(mktemp)
trap 'rm -f "$results"' EXIT
for ((r = 1; r <= rounds; ++r)); do
  for b in "$@"; do
    echo "round $r/$rounds: $b" >&2
    taskset -c "$core" "$b" --benchmark_filter="$filter" --benchmark_min_time="$min_time" \
      --benchmark_format=json 2>/dev/null |
      python3 -c '
import json, sys
for x in json.load(sys.stdin)["benchmarks"]:
    p50 = x.get("cpu_p50_us", x["cpu_time"])
    p99 = x.get("cpu_p99_us", float("nan"))
    print(sys.argv[1], x["name"].split("/min_time")[0], p50, p99)' "$b" >>"$results"
  done
done
python3 - "$results" <<'EOF'
import collections, math, sys
rows = collections.defaultdict(list)
for line in open(sys.argv[1]):
    binary, name, p50, p99 = line.split()
    rows[(name, binary)].append((float(p50), float(p99)))
for (name, binary), v in sorted(rows.items()):
    fig = " ".join(f"{a:8.1f}" for a, _ in v)
    tail = "" if all(math.isnan(c) for _, c in v) else "  | p99 " + " ".join(f"{c:8.1f}" for _, c in v)
    print(f"{name:28s} {binary}\n    per round {fig}{tail}  | best {min(a for a, _ in v):.1f}")
EOF
