#!/usr/bin/python3
"""Plots an FRNet training run (log.jsonl of train/train_frnet.py) as a PNG:
the training loss over steps, and the validation rank-1 identification rate
and TAR at FAR = 0.001 over steps (with Hf, trained on H and tested on F,
where the run has it). A resumed run logs some steps twice: the later entry
is kept."""
import argparse
import json
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_log(path):
    """Train and val rows by step, the last entry of each step kept, in step order."""
    rows = {"train": {}, "val": {}}
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line:
                r = json.loads(line)
                rows.setdefault(r.get("kind"), {})[r["step"]] = r
    return [rows["train"][s] for s in sorted(rows["train"])], [rows["val"][s] for s in sorted(rows["val"])]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("log", help="log.jsonl")
    ap.add_argument("-o", "--output", required=True, help="PNG to write")
    ap.add_argument("--title", help="figure title (default: from the run's args.json)")
    args = ap.parse_args()
    train, val = read_log(args.log)
    run = {}
    args_json = os.path.join(os.path.dirname(os.path.abspath(args.log)), "args.json")
    if os.path.exists(args_json):
        with open(args_json) as f:
            run = json.load(f)
    setting = run.get("setting") or next((k for k in ("F", "H", "L", "S") if val and k in val[0]), "?")
    batch = run.get("batch")
    xlabel = f"step (global batch {batch})" if batch else "step"

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    ax = axes[0]
    if train:
        ax.plot([r["step"] for r in train], [r["loss"] for r in train], label="training loss (mean per log interval)")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("AM-Softmax loss (nats)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()

    ax = axes[1]
    for name, style in ((setting, "-"), ("Hf", "--")):
        rows = [r for r in val if isinstance(r.get(name), dict) and "rank1" in r[name]]
        if not rows:
            continue
        steps = [r["step"] for r in rows]
        ax.plot(steps, [100 * r[name]["rank1"] for r in rows], style, color="C0", marker=".",
                label=f"{name}: rank-1 identification")
        tar = [(r["step"], 100 * r[name]["tar_at_far"]) for r in rows if "tar_at_far" in r[name]]
        if tar:
            ax.plot(*zip(*tar), style, color="C1", marker=".", label=f"{name}: TAR at FAR = 0.1%")
    ax.set_ylim(0, 102)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("validation rate (%)")
    ax.grid(True, alpha=0.3)
    if ax.lines:
        ax.legend(loc="lower right")
    else:
        ax.text(0.5, 0.5, "no validation entries", ha="center", va="center", transform=ax.transAxes)

    if args.title:
        title = args.title
    else:
        width = run.get("width")
        title = f"FRNet training, setting {setting}" + (f", ResNet-18 width {width}" if width else "")
        if run.get("world_size", 1) > 1:
            title += f", {run['world_size']} ranks"
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)


if __name__ == "__main__":
    main()
