#!/usr/bin/python3
"""Exports a DRNet checkpoint (train/train_drnet.py) to the nn/ model format
and writes the calibration inputs for post-training quantisation.

The training head predicts translation / 10 mm (train_drnet.T_SCALE); the
factor is folded into the head's last three rows here, so the exported
network outputs (qw, qx, qy, qz, tx, ty, tz) with t in mm, as
pipeline/drnet_registration.h reads it.

Calibration inputs come from training shards only (never validation or test
seeds): --calibration N samples, spread over kinds (standard, difficult,
second pass), as raw float32 N x 6 x S x S (nn/FORMAT.md's calibration file).
"""
import argparse
import glob
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_nn  # noqa: E402
import nets  # noqa: E402
from train_drnet import T_SCALE  # noqa: E402


def load_model(checkpoint):
    ck = torch.load(checkpoint, map_location="cpu")
    args = ck["args"]
    model = nets.ResNet18(in_channels=6, width=args["width"], fc_dim=512, outputs=7, input_scale=1.0 / 50.0)
    model.load_state_dict(ck["model"])
    model.eval()
    return model, ck


def fold_translation_scale(model):
    with torch.no_grad():
        model.head.weight[4:] *= T_SCALE
        model.head.bias[4:] *= T_SCALE
    return model


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("-o", "--output", required=True, help="model file (.sfnn)")
    ap.add_argument("--map-size", type=int, default=64)
    ap.add_argument("--calibration-data", help="training shard directory to draw calibration inputs from")
    ap.add_argument("--calibration", type=int, default=256, help="calibration inputs to write")
    ap.add_argument("--calibration-out", help="raw float32 file of the calibration inputs")
    args = ap.parse_args()
    model, ck = load_model(args.checkpoint)
    fold_translation_scale(model)
    export_nn.export(model, (6, args.map_size, args.map_size), args.output)
    print(f"wrote {args.output} (step {ck['state']['step']}, {ck['state']['elapsed'] / 3600:.2f} h)", file=sys.stderr)
    if args.calibration_data and args.calibration_out:
        shards = sorted(glob.glob(os.path.join(args.calibration_data, "shard_*[0-9].npz")))
        rng = np.random.default_rng(0)
        picked, per = [], max(1, args.calibration // max(1, min(len(shards), 16)))
        for path in rng.choice(shards, size=min(len(shards), 16), replace=False):
            d = np.load(path)
            picked.append(d["maps"][rng.choice(d["maps"].shape[0], size=per, replace=False)].astype(np.float32))
        data = np.concatenate(picked)[: args.calibration]
        data.tofile(args.calibration_out)
        print(f"wrote {data.shape[0]} calibration inputs to {args.calibration_out}", file=sys.stderr)


if __name__ == "__main__":
    main()
