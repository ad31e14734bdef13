#!/usr/bin/python3
"""Evaluates DRNet checkpoints in PyTorch (one network pass, the paper's
"Ours") on protocol pairs: used for the loss ablation (Table 3), where four
networks are compared on the same pairs. The shipped model's figures come
from `sparseface eval registration` (C++, fp32 and int8, all methods).

Pairs: --set standard|difficult, --pairs N from --first-identity (default the
set's test identities: standard 1,000,000, difficult 1,010,000; measuring
only, the checkpoints were chosen on validation seeds). Prints a table, or
JSON with --json.
"""
import argparse
import json
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import nets  # noqa: E402
from train_drnet import rotation_error_deg, split_outputs  # noqa: E402

FIRST = {"standard": 1_000_000, "difficult": 1_010_000}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoints", nargs="+", help="name=path.pt")
    ap.add_argument("--set", default="difficult", choices=["standard", "difficult"])
    ap.add_argument("--pairs", type=int, default=500)
    ap.add_argument("--first-identity", type=int)
    ap.add_argument("--map-size", type=int, default=64)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import sparseface as sf
    synth = sf.Synthesizer()
    first = args.first_identity if args.first_identity is not None else FIRST[args.set]
    batch = synth.registration_batch(list(range(first, first + args.pairs)), args.set, args.map_size)
    maps, truth = torch.from_numpy(batch["maps"]), torch.from_numpy(batch["truth"]).float()
    rows = []
    for spec in args.checkpoints:
        name, path = spec.split("=", 1)
        ck = torch.load(path, map_location="cpu")
        model = nets.ResNet18(6, ck["args"]["width"], 512, 7, 1.0 / 50.0)
        model.load_state_dict(ck["model"])
        model.eval()
        with torch.no_grad():
            q, t = split_outputs(torch.cat([model(maps[i:i + 100]) for i in range(0, len(maps), 100)]))
        rot = rotation_error_deg(q, truth[:, :4]).numpy()
        tr = (t - truth[:, 4:]).norm(dim=1).numpy()
        rows.append({"method": name, "loss": ck["args"]["loss"], "steps": ck["state"]["step"],
                     "rot_mean_deg": float(rot.mean()), "rot_median_deg": float(np.median(rot)),
                     "trans_mean_mm": float(tr.mean()), "trans_median_mm": float(np.median(tr)),
                     "failure_rate": float(((rot > 5) | (tr > 5)).mean())})
    if args.json:
        print(json.dumps({"set": args.set, "pairs": args.pairs, "first_identity": first, "methods": rows}, indent=1))
        return
    print(f"{args.set} set, {args.pairs} pairs from identity {first}, one DRNet pass")
    print(f"{'method':24} {'loss':14} {'steps':>6} {'rot mean':>9} {'rot med':>8} {'t mean':>7} {'t med':>6} {'fail':>6}")
    for r in rows:
        print(f"{r['method']:24} {r['loss']:14} {r['steps']:6d} {r['rot_mean_deg']:9.3f} {r['rot_median_deg']:8.3f} "
              f"{r['trans_mean_mm']:7.3f} {r['trans_median_mm']:6.3f} {100 * r['failure_rate']:5.1f}%")


if __name__ == "__main__":
    main()
