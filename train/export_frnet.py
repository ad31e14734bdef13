#!/usr/bin/python3
"""Exports an FRNet checkpoint (train/train_frnet.py) to the nn/ model format,
with the calibration inputs for post-training quantisation and a check
fixture: real validation inputs and PyTorch's embeddings of them, which
tests/pipeline/frnet_model_test.cpp compares with the C++ runtime's.

Calibration inputs come from training shards only (never validation or test
seeds): --calibration N samples of the checkpoint's setting, spread over
shards, as raw float32 N x C x S x S (nn/FORMAT.md's calibration file).
The check fixture (--check-out PREFIX): PREFIX.in holds --check K validation
inputs (float32 K x C x S x S), PREFIX.out PyTorch's embeddings (K x 512).

Then quantise: sparseface nn quantize -m FP32.sfnn -c CALIB -o OUT.sfnn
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


def load_model(checkpoint):
    ck = torch.load(checkpoint, map_location="cpu")
    m = ck["meta"]
    channels = m["in_channels"]
    model = nets.ResNet18(in_channels=channels, width=m["width"], fc_dim=m["fc_dim"], embedding=True,
                          input_scale=m["input_scale"])
    model.load_state_dict(ck["model"])
    model.eval()
    return model, ck, channels


def pick(directory, key, count, seed):
    shards = sorted(p for p in glob.glob(os.path.join(directory, "shard_*.npz")) if not p.endswith(".partial.npz"))
    if not shards:
        sys.exit(f"export_frnet: no shards in {directory}")
    rng = np.random.default_rng(seed)
    chosen = rng.choice(shards, size=min(len(shards), 16), replace=False)
    per = max(1, -(-count // len(chosen)))
    out = []
    for path in chosen:
        x = np.load(path)[key]
        out.append(x[rng.choice(x.shape[0], size=min(per, x.shape[0]), replace=False)].astype(np.float32))
    return np.concatenate(out)[:count]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("-o", "--output", required=True, help="fp32 model file (.sfnn)")
    ap.add_argument("--calibration-data", help="training shard directory for the calibration inputs")
    ap.add_argument("--calibration", type=int, default=256)
    ap.add_argument("--calibration-out", help="raw float32 file of the calibration inputs")
    ap.add_argument("--check-data", help="validation shard directory for the check fixture")
    ap.add_argument("--check", type=int, default=8)
    ap.add_argument("--check-out", help="fixture prefix: writes PREFIX.in and PREFIX.out")
    args = ap.parse_args()
    model, ck, channels = load_model(args.checkpoint)
    setting, size = ck["meta"]["setting"], None
    data_dir = args.calibration_data or args.check_data
    if data_dir:
        size = np.load(sorted(glob.glob(os.path.join(data_dir, "shard_*[0-9].npz")))[0])[setting].shape[-1]
    size = size or 64
    export_nn.export(model, (channels, size, size), args.output)
    print(f"wrote {args.output} (setting {setting}, {channels} x {size} x {size})", file=sys.stderr)
    if args.calibration_data and args.calibration_out:
        x = pick(args.calibration_data, setting, args.calibration, 0)
        x.tofile(args.calibration_out)
        print(f"wrote {x.shape[0]} calibration inputs to {args.calibration_out}", file=sys.stderr)
    if args.check_data and args.check_out:
        x = pick(args.check_data, setting, args.check, 1)
        with torch.no_grad():
            y = model(torch.from_numpy(x)).numpy()
        x.astype("<f4").tofile(args.check_out + ".in")
        y.astype("<f4").tofile(args.check_out + ".out")
        print(f"wrote {x.shape[0]} check inputs and embeddings to {args.check_out}.in/.out", file=sys.stderr)


if __name__ == "__main__":
    main()
