#!/usr/bin/env python3
"""Checks the rule of the layers (docs/ARCHITECTURE.md): every #include "x/..."
in a top-level folder names a folder that folder may use, so no folder
includes a layer above it and no two folders include each other.

  scripts/check_layers.py [--root DIR]    exit 0 clean, 1 with the offending lines

CTest runs it (the test `layers`); the link lines are checked by CMake itself
(cmake/layers.cmake).
"""
import argparse
import pathlib
import re
import sys

# What each layer may include besides itself, lowest first. capture/sim is
# the lab's simulated module: above synth, unlike the rest of capture.
ALLOWED = {
    "common": set(),
    "frames": {"common"},
    "geometry": {"common", "frames"},
    "nn": {"common"},
    "io": {"common", "frames", "geometry"},
    "capture": {"common", "frames", "io"},
    "synth": {"common", "frames", "geometry", "io"},
    "capture/sim": {"common", "frames", "geometry", "io", "synth", "capture"},
    "pipeline": {"common", "frames", "geometry", "nn"},
    "baselines": {"common", "frames", "geometry", "io", "nn", "capture"},
    "eval": {"common", "frames", "geometry", "io", "nn", "capture", "capture/sim", "synth", "pipeline", "baselines"},
    "apps": {"common", "frames", "geometry", "io", "nn", "capture", "capture/sim", "synth", "pipeline", "baselines",
             "eval"},
}
# Code outside the layers (tests, benchmarks, bindings) may use any layer but apps/.
USERS = {"tests", "bench", "python"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_0-9]+)/([^"]+)"')


def layer_of(rel: pathlib.PurePosixPath) -> str:
    parts = rel.parts
    if len(parts) > 2 and parts[0] == "capture" and parts[1] == "sim":
        return "capture/sim"
    return parts[0]


def target_of(folder: str, rest: str) -> str:
    if folder == "capture" and rest.startswith("sim/"):
        return "capture/sim"
    return folder


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=pathlib.Path(__file__).resolve().parent.parent, type=pathlib.Path)
    args = parser.parse_args()
    root = args.root
    layers = set(ALLOWED) | {"capture"}
    problems = []
    checked = 0
    for path in sorted(root.rglob("*")):
        if path.suffix not in {".h", ".cpp", ".hpp", ".cc"} or "build" in path.relative_to(root).parts[:1]:
            continue
        rel = pathlib.PurePosixPath(path.relative_to(root).as_posix())
        source = layer_of(rel)
        if source not in ALLOWED and source not in USERS:
            continue
        checked += 1
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = target_of(m.group(1), m.group(2))
            if target not in layers or target == source:
                continue
            if source in USERS:
                ok = target != "apps"
            else:
                ok = target in ALLOWED[source]
            if not ok:
                problems.append(f"{rel}:{number}: {source}/ may not include {target}/ ({line.strip()})")
    for p in problems:
        print(p)
    print(f"check_layers: {checked} files, {len(problems)} includes against the rule")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
