#!/usr/bin/python3
"""PyTorch's figures for the networks of bench/nn_bench.cpp, batch 1, one thread.

Same architecture (train/nets.py's ResNet18) and sizes as nn_bench; weights
seeded at random (timing does not depend on them). Paths:
  fp32      TorchScript, frozen with torch.jit.optimize_for_inference (oneDNN;
            eager fp32 at batch 1 falls back to Debian's slow BLAS, see
            ../shared/notes/pytorch.md)
  onednn    int8, FX graph-mode post-training static quantisation, engine onednn
  qnnpack   the same with engine qnnpack
Prints one line per network and path (median wall ms and median thread CPU
ms over --repeats timed runs, GMAC/s), or JSON with --json.

  taskset -c 0 /usr/bin/python3 bench/torch_nn_bench.py [--json] [--only drnet_half_6x64]
"""
import argparse
import json
import os
import statistics
import sys
import time

import torch
from torch.ao.quantization import get_default_qconfig_mapping
from torch.ao.quantization.quantize_fx import convert_fx, prepare_fx

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))
from nets import ResNet18, multiply_accumulates  # noqa: E402

NETWORKS = {  # name: (in_channels, width, size, embedding), as nn/random_resnet.h
    "drnet_half_6x64": (6, 32, 64, False),
    "resnet18_6x256": (6, 64, 256, False),
    "resnet18_1x256": (1, 64, 256, True),
}


def timed(fn, x, repeats, warmup=3):
    with torch.no_grad():
        for _ in range(warmup):
            fn(x)
        wall, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.thread_time()
            fn(x)
            cpu.append(time.thread_time() - c0)
            wall.append(time.perf_counter() - t0)
    return statistics.median(wall) * 1e3, statistics.median(cpu) * 1e3


def int8_module(net, engine, shape):
    torch.backends.quantized.engine = engine
    example = (torch.rand(1, *shape) * 2 - 1,)
    prepared = prepare_fx(net, get_default_qconfig_mapping(engine), example)
    with torch.no_grad():
        for k in range(4):
            prepared(torch.rand(1, *shape, generator=torch.Generator().manual_seed(k)) * 2 - 1)
    q = convert_fx(prepared)
    return torch.jit.freeze(torch.jit.trace(q, example).eval())


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true")
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--only", help="one network name")
    args = p.parse_args()
    torch.set_num_threads(1)
    rows = []
    for name, (cin, width, size, embedding) in NETWORKS.items():
        if args.only and name != args.only:
            continue
        torch.manual_seed(1)
        shape = (cin, size, size)
        net = ResNet18(in_channels=cin, width=width, embedding=embedding).eval()
        macs = multiply_accumulates(net, shape)
        x = torch.rand(1, *shape) * 2 - 1
        with torch.no_grad():
            fp32 = torch.jit.optimize_for_inference(torch.jit.freeze(torch.jit.trace(net, (x,)).eval()))
        paths = {"fp32": fp32}
        for engine in ("onednn", "qnnpack"):
            paths[engine] = int8_module(ResNet18(in_channels=cin, width=width, embedding=embedding).eval(), engine,
                                        shape)
        for path, fn in paths.items():
            if path != "fp32":
                torch.backends.quantized.engine = path
            ms, cpu_ms = timed(fn, x, args.repeats)
            rows.append({"network": name, "path": "torch_" + path, "ms": ms, "cpu_ms": cpu_ms, "mmac": macs / 1e6,
                         "gmac_per_s": macs / ms / 1e6})
            if not args.json:
                print(f"{name:18s} torch_{path:8s} {ms:9.3f} ms {macs / ms / 1e6:8.1f} GMAC/s   "
                      f"cpu {cpu_ms:9.3f} ms {macs / cpu_ms / 1e6:8.1f} GMAC/s", flush=True)
    if args.json:
        print(json.dumps({"torch": torch.__version__, "threads": 1, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
