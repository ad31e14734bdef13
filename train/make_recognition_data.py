#!/usr/bin/python3
"""Writes FRNet training or validation data as shards of numpy arrays.

The identities and scans are the protocol's recognition training set
(synth/recognition_sets.h: scan 0 neutral and frontal, the others with a
random named expression, pose and, one scan in five, an occluder). Every
scan gets its inputs in all four settings from the product's own C++ code
(eval/recognition_inputs.h through the bindings): F the burst registered by
DRNet and fused, H the dense scan, L the reference frame, S the 6 frames
stacked; each aligned to the canonical face and rendered the same way.

Shard k holds the scans of identities first + k * shard ..:
  F, H, L  (n, 1, S, S) float16     S (n, 6, S, S) float16
  subject  (n,) int32  identity seed - --subject-base (default --first-identity): directories made with
                       one base can be merged (training seeds start at 0, so base 0 gives the seed itself)
  scan     (n,) int32  0 = the gallery scan
  identity_seed (n,) int64
  fused (n,) bool, trusted (n,) int8, F_fitness (n,) float32: how the burst went
Shards are written as train/shards.py says (atomically; a rerun skips the
shards already there).

Never give it test seeds (1,000,000 and up): training 0..99,999, validation
100,000..199,999.
"""
import argparse

import numpy as np

from shards import pending_shards, save_shard, write_shards


def make_shard(job):
    first, count, path, subject0, args = job
    import sparseface as sf
    entries = sf.recognition_training_set(first, count, args.scans)
    items = entries["gallery"] + entries["probes"]
    items.sort(key=lambda e: (e["identity_seed"], e["scan"]))
    n, s = len(items), args.map_size
    out = {k: np.zeros((n, 1, s, s), np.float16) for k in ("F", "H", "L")}
    out["S"] = np.zeros((n, 6, s, s), np.float16)
    subject = np.zeros(n, np.int32)
    scan = np.zeros(n, np.int32)
    seed = np.zeros(n, np.int64)
    fused = np.zeros(n, bool)
    trusted = np.zeros(n, np.int8)
    fitness = np.zeros(n, np.float32)
    for i, e in enumerate(items):
        d = make_shard.inputs.inputs(e)
        for k in ("F", "H", "L", "S"):
            out[k][i] = d[k]
        subject[i] = subject0 + (e["identity_seed"] - first)
        scan[i], seed[i] = e["scan"], e["identity_seed"]
        fused[i], trusted[i], fitness[i] = d["fused"], d["trusted"], d["F_fitness"]
    save_shard(path, subject=subject, scan=scan, identity_seed=seed, fused=fused, trusted=trusted, F_fitness=fitness,
               **out)
    return path, n


def init_worker(args):
    import sparseface as sf
    make_shard.synth = sf.Synthesizer(args.facemodel)
    make_shard.inputs = sf.RecognitionInputs(make_shard.synth, args.drnet_model or "", args.canonical_face or "",
                                             args.map_size, pose=args.pose)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--first-identity", type=int, default=0)
    ap.add_argument("--identities", type=int, default=888, help="the protocol's 888 by default")
    ap.add_argument("--subject-base", type=int, help="subject = identity seed - this (default: --first-identity)")
    ap.add_argument("--scans", type=int, default=15, help="scans per identity (scan 0 is the gallery scan)")
    ap.add_argument("--shard", type=int, default=24, help="identities per shard")
    ap.add_argument("--map-size", type=int, default=64)
    ap.add_argument("--drnet-model", help="default: models/drnet/drnet.sfnn")
    ap.add_argument("--canonical-face", help="default: models/frnet/canonical_face.ply")
    ap.add_argument("--pose", choices=["canonical", "centroid"], default="canonical",
                    help="canonical: aligned to the canonical face (the product); centroid: as the sensor saw it "
                         "(the pose-handling ablation)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--facemodel", default=None)
    args = ap.parse_args()
    base = args.first_identity if args.subject_base is None else args.subject_base
    jobs = [(first, count, path, first - base, args)
            for first, count, path in pending_shards(args.out, args.first_identity, args.identities, args.shard)]
    write_shards(args.out, jobs, make_shard, args.workers, init_worker, (args,))

if __name__ == "__main__":
    main()
