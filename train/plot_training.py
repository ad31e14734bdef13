#!/usr/bin/python3
"""Plots a training run's validation curves (log.jsonl of train_drnet.py) as a
PNG: mean rotation and translation error per validation kind over steps."""
import argparse
import json

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("log", help="log.jsonl")
    ap.add_argument("-o", "--output", required=True, help="PNG to write")
    args = ap.parse_args()
    rows = [json.loads(line) for line in open(args.log)]
    steps = [r["step"] for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for kind in ("standard", "difficult", "second_pass"):
        axes[0].plot(steps, [r[kind]["rot_mean_deg"] for r in rows], label=kind.replace("_", " "))
        axes[1].plot(steps, [r[kind]["trans_mean_mm"] for r in rows], label=kind.replace("_", " "))
    for ax, name in zip(axes, ("mean rotation error (deg)", "mean translation error (mm)")):
        ax.set_yscale("log")
        ax.set_xlabel("step (batch 32)")
        ax.set_ylabel(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("DRNet validation (identities 100,000..100,999), one network pass")
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)


if __name__ == "__main__":
    main()
