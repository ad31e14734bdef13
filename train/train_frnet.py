#!/usr/bin/python3
"""Trains FRNet: one recognition setting's map in, a 512-d L2-normalised
embedding out (nets.ResNet18 with embedding=True; width 32 is the half-width
network, 64 the paper's).

Data: train/make_recognition_data.py's shards (shard_XXXX.npz; names ending
.partial.npz are still being written and are skipped). --setting picks the
input array: F (fused burst), H (dense scan), L (one sparse frame), each
1 x S x S, or S (the six sparse frames as six channels). Map values are
heights, 0 = no data. The training directory is re-scanned at the start of
every epoch, so shards that the generator writes meanwhile join the next
epoch; an epoch is one pass over the samples loaded at its start.

Loss: AM-Softmax (Wang et al. 2018, "Additive Margin Softmax for Face
Verification"): logits s * (cos(theta_j) - m [j = y]) with the class weights
(512 x identities) L2-normalised per class, s = 30 and m = 0.35 by default
(the paper's released values). The class count is the largest subject index
seen plus one (or --identities); when new shards bring new subjects, the
weight matrix grows and Adam's moments grow with it (zeros for the new
classes).

Augmentation (training only, --no-augment turns it off), per sample, from a
seeded generator of each rank:
- an in-plane rotation about the map centre (the canonical nose tip), uniform
  within +-10 degrees (the paper's pose augmentation), and a translation
  uniform within +-3 pixels of the map in x and y, one transform for all
  channels of a sample (all six sparse frames of S move together);
- resampling keeps 0 as "no data": by default the values and the validity
  mask (value != 0, per channel) are both resampled bilinearly and divided
  (normalised interpolation), and a pixel is data where the resampled mask
  is at least 0.5. Inside the face this is plain bilinear interpolation;
  at the face's edge and at holes the no-data zeros never blend into the
  heights (which plain bilinear would do, inventing a ramp down to 0), and
  the validity boundary moves with the transform as nearest-neighbour
  sampling would move it. --interp nearest uses nearest-neighbour sampling
  instead (exact values, but a staircase along smooth surfaces);
- 1 to 6 rectangular occlusion patches set to 0 (no data), each side drawn
  uniformly from 2 to 20 pixels at 256 x 256, scaled by S / 256 (at least 2
  pixels), placed uniformly inside the map. Heights towards the sensor make
  a missing region read as "far", as an occluder's hole in the data would.

Schedule: Adam, --lr with a cosine to 1% of it over the budget, which is
--epochs, --steps or --hours (wall clock, like train_drnet.py), whichever
ends first among those given (30 epochs if none is). The learning rate is a
function of that progress alone, so --resume restores the schedule from the
step, epoch and elapsed time kept in last.pt, together with the model, the
class weights, Adam's state, the position in the epoch and each rank's
augmentation generator.

Validation (--val, identities no training scan uses), every --val-every
steps and at the end: every validation sample is embedded; the gallery is
scan 0 of each subject, the probes all other scans; cosine similarity of all
probe-gallery pairs (different subjects are impostors). Reported: rank-1
identification (closed set: probes whose subject has a gallery scan), TAR at
FAR = 0.001 and the EER. With --setting H the F maps of the validation data
are embedded too and reported as Hf (trained on H, tested on F). best.pt is
the checkpoint with the highest rank-1 (ties: TAR), last.pt the newest.
Checkpoints hold {"model": the network's state dict, "head", "opt", "state",
"rng", "args", "meta"}; train/export_nn.py --checkpoint reads the "model"
entry (see the export command printed at the end).

Distributed: the script runs unchanged under torchrun (torchrun --standalone
--nproc_per_node=2 train/train_frnet.py ...). WORLD_SIZE/RANK select the
gloo backend; every rank takes its share of each epoch's permutation (the
same permutation on all ranks, from --seed and the epoch); --batch is the
global batch, split over the ranks; the network is wrapped in
DistributedDataParallel and the class weights' gradient is all-reduced
beside it. Rank 0 alone scans the data directory (the others load the shard
list it broadcasts), validates, logs and writes checkpoints. Debian's torch
1.13 on Python 3.11 needs torchrun --redirects 0:1 --tee 0:1 as well: its
defaults ("0") fail to parse there ("'NoneType' object has no attribute
'get'") because 3.11's enum iteration leaves out Std.NONE; these values
tee rank 0's stdout, which this script does not use.

Progress goes to stderr; JSON lines to <out>/log.jsonl ("kind": "train"
lines with loss, accuracy, learning rate and samples/s; "kind": "val" lines
with the metrics); the arguments to <out>/args.json.
"""
import argparse
import glob
import hashlib
import json
import math
import os
import sys
import time
import zipfile

import numpy as np
import torch
import torch.distributed as dist
import torch.nn as nn
import torch.nn.functional as F
from torch.nn.parallel import DistributedDataParallel

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import nets  # noqa: E402

SETTINGS = ("F", "H", "L", "S")
FC_DIM = 512
FAR_TARGET = 1e-3
DEFAULT_EPOCHS = 30


# ---------------------------------------------------------------- data

class Shards:
    """The shards of one directory loaded so far: the arrays named in `keys`
    (float16 maps), with subject and scan of every sample concatenated."""

    def __init__(self, directory, keys):
        self.directory, self.keys = directory, tuple(keys)
        self.names = []                      # basenames, in load order
        self.maps = {k: [] for k in self.keys}
        self.starts = [0]                    # first global index of each shard, then the total
        self.subject = torch.zeros(0, dtype=torch.int64)
        self.scan = torch.zeros(0, dtype=torch.int64)
        self._starts_t = torch.zeros(0, dtype=torch.int64)

    def __len__(self):
        return self.starts[-1]

    def new_names(self):
        """Finished shards present in the directory and not loaded yet, sorted."""
        have = set(self.names)
        names = [os.path.basename(p) for p in glob.glob(os.path.join(self.directory, "shard_*.npz"))]
        return sorted(n for n in names if n not in have and not n.endswith(".partial.npz"))

    def load(self, names, strict=False):
        """Loads `names` in order; returns those loaded. A shard that cannot be
        read stops the loading (strict=False: it is retried at the next scan)."""
        done = []
        for name in names:
            try:
                with np.load(os.path.join(self.directory, name)) as d:
                    missing = [k for k in self.keys + ("subject", "scan") if k not in d.files]
                    if missing:
                        raise SystemExit(f"{name}: no array {', '.join(missing)} (has {', '.join(d.files)})")
                    arrays = {k: torch.from_numpy(np.ascontiguousarray(d[k], dtype=np.float16)) for k in self.keys}
                    subject = torch.from_numpy(d["subject"].astype(np.int64))
                    scan = torch.from_numpy(d["scan"].astype(np.int64))
            except (OSError, EOFError, ValueError, zipfile.BadZipFile) as e:   # a shard not fully written
                if strict:
                    raise
                print(f"{name}: not readable yet ({e}); retried later", file=sys.stderr, flush=True)
                break
            n = subject.shape[0]
            for k, a in arrays.items():
                if a.dim() != 4 or a.shape[0] != n or a.shape[2] != a.shape[3]:
                    raise ValueError(f"{name}: {k} has shape {tuple(a.shape)}, (N, C, S, S) with N = {n} expected")
                if self.maps[k] and a.shape[1:] != self.maps[k][0].shape[1:]:
                    raise ValueError(f"{name}: {k} is {tuple(a.shape[1:])}, earlier shards "
                                     f"{tuple(self.maps[k][0].shape[1:])}")
                self.maps[k].append(a)
            self.names.append(name)
            self.starts.append(self.starts[-1] + n)
            self.subject = torch.cat([self.subject, subject])
            self.scan = torch.cat([self.scan, scan])
            done.append(name)
        self._starts_t = torch.tensor(self.starts[:-1], dtype=torch.int64)
        return done

    def shape(self, key):
        return tuple(self.maps[key][0].shape[1:])

    def gather(self, key, idx):
        """Samples `idx` (global indices) of array `key` as float32."""
        shard = torch.searchsorted(self._starts_t, idx, right=True) - 1
        out = torch.empty((idx.shape[0],) + self.shape(key), dtype=torch.float32)
        for s in torch.unique(shard).tolist():
            m = shard == s
            out[m] = self.maps[key][s][idx[m] - self.starts[s]].float()
        return out

    def all(self, key):
        return torch.cat(self.maps[key]) if self.maps[key] else torch.zeros(0)


def epoch_batches(n, epoch, seed, rank, world, rank_batch):
    """This rank's batches of one epoch over samples 0..n-1: one permutation
    from (seed, epoch), the same on every rank, cut into global batches of
    world * rank_batch (the remainder left out), each split over the ranks."""
    g = torch.Generator().manual_seed(seed * 1_000_003 + epoch)
    perm = torch.randperm(n, generator=g)
    steps = n // (world * rank_batch)
    return perm[:steps * world * rank_batch].view(steps, world, rank_batch)[:, rank]


# ---------------------------------------------------------------- augmentation

def augment(x, gen, max_deg=10.0, max_shift=3.0, max_patches=6, patch_side_256=20.0, interp="bilinear"):
    """Rotation, translation and occlusion patches of a batch (B, C, S, S) of
    maps, per sample, keeping 0 as no data (module docstring)."""
    b, c, s, _ = x.shape
    angle = (torch.rand(b, generator=gen) * 2 - 1) * math.radians(max_deg)
    # affine_grid works in normalised coordinates: the map spans 2 units over
    # s pixels (align_corners=False), so one pixel is 2 / s.
    shift = (torch.rand(b, 2, generator=gen) * 2 - 1) * (max_shift * 2.0 / s)
    cos, sin = torch.cos(angle), torch.sin(angle)
    theta = torch.stack([torch.stack([cos, -sin, shift[:, 0]], 1), torch.stack([sin, cos, shift[:, 1]], 1)], 1)
    grid = F.affine_grid(theta, list(x.shape), align_corners=False)
    if interp == "nearest":
        x = F.grid_sample(x, grid, mode="nearest", padding_mode="zeros", align_corners=False)
    else:
        valid = (x != 0).to(x.dtype)
        num = F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
        den = F.grid_sample(valid, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
        x = torch.where(den >= 0.5, num / den.clamp_min(1e-6), torch.zeros_like(num))

    # Occlusion patches: up to max_patches per sample, the first n of them used.
    side_max = max(2, int(round(patch_side_256 * s / 256.0)))
    n = torch.randint(1, max_patches + 1, (b, 1), generator=gen)
    w = torch.randint(2, side_max + 1, (b, max_patches), generator=gen)
    h = torch.randint(2, side_max + 1, (b, max_patches), generator=gen)
    x0 = (torch.rand(b, max_patches, generator=gen) * (s - w + 1)).floor()
    y0 = (torch.rand(b, max_patches, generator=gen) * (s - h + 1)).floor()
    used = torch.arange(max_patches)[None, :] < n
    pix = torch.arange(s)
    in_x = (pix >= x0[..., None]) & (pix < (x0 + w)[..., None]) & used[..., None]   # (b, patches, s)
    in_y = (pix >= y0[..., None]) & (pix < (y0 + h)[..., None])
    hidden = (in_y[..., :, None] & in_x[..., None, :]).any(1)                       # (b, s, s)
    return x.masked_fill(hidden[:, None], 0.0)


# ---------------------------------------------------------------- loss

class AMSoftmax(nn.Module):
    """Additive margin softmax over per-class L2-normalised weights (dim x classes)."""

    def __init__(self, dim, classes, scale, margin, seed):
        super().__init__()
        self.scale, self.margin = float(scale), float(margin)
        g = torch.Generator().manual_seed(seed)
        # Columns of about unit length, so that Adam's steps are a small share of them.
        self.weight = nn.Parameter(torch.randn(dim, classes, generator=g) / math.sqrt(dim))

    @property
    def classes(self):
        return self.weight.shape[1]

    def forward(self, emb, labels):
        cos = emb @ F.normalize(self.weight, dim=0)
        logits = self.scale * cos.scatter_add(1, labels[:, None], torch.full_like(cos[:, :1], -self.margin))
        return F.cross_entropy(logits, labels), cos


def grow_classes(head, opt, classes, seed):
    """Widens the class weights to `classes` columns. The new columns come from
    a generator seeded by (seed, classes), so every rank draws the same ones.
    Adam's first moments get zero columns; its second moments start at the
    mean of the old columns: the parameter's step count (and so the bias
    correction) is shared by all columns, and zero second moments would let
    the new columns take several times the usual step for their first few
    dozen steps."""
    old = head.weight
    if classes <= old.shape[1]:
        return
    g = torch.Generator().manual_seed(seed * 1_000_003 + classes)
    extra = torch.randn(old.shape[0], classes - old.shape[1], generator=g) / math.sqrt(old.shape[0])
    new = nn.Parameter(torch.cat([old.detach(), extra], 1))
    state = opt.state.pop(old, None)
    for group in opt.param_groups:
        group["params"] = [new if p is old else p for p in group["params"]]
    if state is not None:
        for k, v in state.items():
            if torch.is_tensor(v) and v.shape == old.shape:
                fill = v.mean(1, keepdim=True) if k in ("exp_avg_sq", "max_exp_avg_sq") else torch.zeros_like(v[:, :1])
                state[k] = torch.cat([v, fill.expand(-1, classes - v.shape[1])], 1).contiguous()
        opt.state[new] = state
    head.weight = new


# ---------------------------------------------------------------- validation

@torch.no_grad()
def embed(net, maps, batch=256):
    was_training = net.training
    net.eval()
    out = torch.cat([net(maps[i:i + batch].float()) for i in range(0, maps.shape[0], batch)])
    net.train(was_training)
    return out


def recognition_metrics(emb, subject, scan, far=FAR_TARGET):
    """Rank-1, TAR at `far` and EER of one set: gallery = scan 0 of each subject
    (its first such sample), probes = every other scan, cosine similarity."""
    gallery_idx = {}
    for i in torch.nonzero(scan == 0).flatten().tolist():
        gallery_idx.setdefault(int(subject[i]), i)
    gal = torch.tensor(sorted(gallery_idx.values()), dtype=torch.int64)
    probe = torch.nonzero(scan != 0).flatten()
    if gal.numel() == 0 or probe.numel() == 0:
        return {"probes": int(probe.numel()), "gallery": int(gal.numel())}
    sim = emb[probe] @ emb[gal].T                                  # probes x gallery
    genuine = subject[probe][:, None] == subject[gal][None, :]
    has_gallery = genuine.any(1)
    rank1 = genuine[torch.arange(probe.numel()), sim.argmax(1)][has_gallery].float().mean().item() \
        if has_gallery.any() else float("nan")
    gen, imp = sim[genuine].double(), sim[~genuine].double()
    report = {"rank1": rank1, "probes": int(probe.numel()), "gallery": int(gal.numel()),
              "genuine_pairs": int(gen.numel()), "impostor_pairs": int(imp.numel())}
    if gen.numel() == 0 or imp.numel() == 0:
        return report
    # Accept when the score is above the threshold; the threshold is the
    # (k+1)-th highest impostor score with k = floor(far * impostors), so at
    # most k impostors are accepted.
    k = int(math.floor(far * imp.numel()))
    threshold = torch.topk(imp, k + 1).values[-1]
    report["tar_at_far"] = (gen > threshold).double().mean().item()
    report["threshold"] = threshold.item()
    # EER: accept the top i scores for every i; where FAR and FRR cross.
    scores = torch.cat([gen, imp])
    is_gen = torch.cat([torch.ones_like(gen), torch.zeros_like(imp)])
    order = torch.argsort(scores, descending=True)
    tp = torch.cumsum(is_gen[order], 0)
    fp = torch.arange(1, scores.numel() + 1, dtype=torch.float64) - tp
    far_i, frr_i = fp / imp.numel(), 1 - tp / gen.numel()
    i = torch.argmin((far_i - frr_i).abs())
    report["eer"] = ((far_i[i] + frr_i[i]) / 2).item()
    return report


def validate(net, val, setting):
    t = time.time()
    report = {setting: recognition_metrics(embed(net, val.all(setting)), val.subject, val.scan)}
    if setting == "H":
        report["Hf"] = recognition_metrics(embed(net, val.all("F")), val.subject, val.scan)
    report["val_s"] = time.time() - t
    return report


def val_key(report, setting):
    r = report.get(setting, {})
    rank1, tar = r.get("rank1", float("nan")), r.get("tar_at_far", float("nan"))
    return (-1.0 if math.isnan(rank1) else rank1, -1.0 if math.isnan(tar) else tar)


# ---------------------------------------------------------------- distributed helpers

class Dist:
    """Rank, world size and the few collectives the loop needs (no-ops alone)."""

    def __init__(self):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_world = int(os.environ.get("LOCAL_WORLD_SIZE", str(self.world)))
        self.on = self.world > 1
        if self.on:
            dist.init_process_group("gloo")

    def broadcast_object(self, obj):
        if not self.on:
            return obj
        box = [obj]
        dist.broadcast_object_list(box, src=0)
        return box[0]

    def gather_objects(self, obj):
        if not self.on:
            return [obj]
        out = [None] * self.world
        dist.all_gather_object(out, obj)
        return out

    def sum_(self, t):
        if self.on:
            dist.all_reduce(t)
        return t

    def broadcast_(self, t):
        if self.on:
            dist.broadcast(t, src=0)
        return t

    def close(self):
        if self.on:
            dist.barrier()
            dist.destroy_process_group()


def sync_new_shards(shards, ddp):
    """Rank 0 scans and loads; the others load what it loaded, in its order."""
    names = shards.load(shards.new_names()) if ddp.rank == 0 else None
    names = ddp.broadcast_object(names)
    if ddp.rank != 0:
        shards.load(names, strict=True)
    return names


def param_checksum(modules):
    h = hashlib.sha256()
    for m in modules:
        for name, p in m.named_parameters():
            h.update(name.encode())
            h.update(p.detach().contiguous().numpy().tobytes())
    return h.hexdigest()


# ---------------------------------------------------------------- main

def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="training shards (train/make_recognition_data.py)")
    ap.add_argument("--val", required=True, help="validation shards (identities no training scan uses)")
    ap.add_argument("--setting", required=True, choices=SETTINGS, help="input array: F, H, L (1 channel) or S (6)")
    ap.add_argument("--out", required=True, help="checkpoint and log directory")
    ap.add_argument("--width", type=int, default=32, help="ResNet-18 width: 32 = half width, 64 = the paper's")
    ap.add_argument("--input-scale", type=float, default=1.0, help="multiplies the input (export: --input-scale)")
    ap.add_argument("--identities", type=int, default=0,
                    help="class count to start with (default: the largest subject index seen + 1; grows with the data)")
    ap.add_argument("--epochs", type=float, default=0,
                    help=f"budget in epochs ({DEFAULT_EPOCHS} if no budget is given)")
    ap.add_argument("--steps", type=int, default=0, help="budget in optimiser steps")
    ap.add_argument("--hours", type=float, default=0, help="wall-clock budget (time spent waiting for data excluded)")
    ap.add_argument("--batch", type=int, default=64, help="global batch (split over the ranks)")
    ap.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate, cosine to 1%% of it")
    ap.add_argument("--weight-decay", type=float, default=5e-4)
    ap.add_argument("--scale", type=float, default=30.0, help="AM-Softmax scale s")
    ap.add_argument("--margin", type=float, default=0.35, help="AM-Softmax additive margin m")
    ap.add_argument("--no-augment", action="store_true", help="no rotation, translation or occlusion")
    ap.add_argument("--max-rotation", type=float, default=10.0, help="in-plane rotation bound (degrees)")
    ap.add_argument("--max-shift", type=float, default=3.0, help="translation bound (pixels of the map)")
    ap.add_argument("--occlusions", type=int, default=6, help="1 to this many occlusion patches per sample")
    ap.add_argument("--occlusion-side", type=float, default=20.0, help="largest patch side (pixels at 256 x 256)")
    ap.add_argument("--interp", choices=["bilinear", "nearest"], default="bilinear",
                    help="resampling of the rotated maps (bilinear: normalised by the validity mask)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0, help="torch threads per process (0: cores / local ranks)")
    ap.add_argument("--val-every", type=int, default=500, help="validate and write last.pt every this many steps")
    ap.add_argument("--log-every", type=int, default=50, help="progress line every this many steps")
    ap.add_argument("--resume", action="store_true", help="continue from <out>/last.pt")
    # Test hook: every rank writes a checksum of its parameters at the end.
    ap.add_argument("--debug-param-checksum", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if not (args.epochs or args.steps or args.hours):
        args.epochs = DEFAULT_EPOCHS
    return args


def save(path, ck):
    torch.save(ck, path + ".tmp")
    os.replace(path + ".tmp", path)


def main(argv=None):
    args = parse_args(argv)
    ddp = Dist()
    rank0 = ddp.rank == 0
    if args.batch % ddp.world:
        raise SystemExit(f"--batch {args.batch} is not a multiple of the {ddp.world} ranks")
    rank_batch = args.batch // ddp.world
    threads = args.threads or max(1, (os.cpu_count() or 1) // max(1, ddp.local_world))
    torch.set_num_threads(threads)
    torch.manual_seed(args.seed)   # the same initial network on every rank

    def say(msg):
        if rank0:
            print(msg, file=sys.stderr, flush=True)

    in_channels = 6 if args.setting == "S" else 1
    net = nets.ResNet18(in_channels=in_channels, width=args.width, fc_dim=FC_DIM, embedding=True,
                        input_scale=args.input_scale)
    head = AMSoftmax(FC_DIM, max(1, args.identities), args.scale, args.margin, args.seed)
    last, best_path = os.path.join(args.out, "last.pt"), os.path.join(args.out, "best.pt")
    state = {"step": 0, "epoch": 0, "epoch_pos": 0, "epoch_shards": None, "elapsed": 0.0, "best": None}
    ck = None
    if args.resume and os.path.exists(last):
        ck = torch.load(last, map_location="cpu")
        meta = ck["meta"]
        if (meta["setting"], meta["in_channels"], meta["width"]) != (args.setting, in_channels, args.width):
            raise SystemExit(f"{last} is setting {meta['setting']}, width {meta['width']}: not this run's")
        net.load_state_dict(ck["model"])
        head.weight = nn.Parameter(ck["head"]["weight"].clone())
        state = ck["state"]
    opt = torch.optim.Adam(list(net.parameters()) + [head.weight], lr=args.lr, weight_decay=args.weight_decay)
    gen = torch.Generator().manual_seed(args.seed * 1_000_003 + 7919 * ddp.rank + 1)
    if ck is not None:
        opt.load_state_dict(ck["opt"])
        if len(ck["rng"]) == ddp.world:
            gen.set_state(ck["rng"][ddp.rank])
        else:  # another world size: a fresh stream per rank, still reproducible
            gen.manual_seed(args.seed * 1_000_003 + 7919 * ddp.rank + 1 + state["step"])
            say(f"resume: last.pt has {len(ck['rng'])} ranks' generators, this run {ddp.world}: reseeded")
        say(f"resumed at step {state['step']}, epoch {state['epoch']} (batch {state['epoch_pos']}), "
            f"{state['elapsed'] / 3600:.2f} h")
    ck = None
    train_net = DistributedDataParallel(net) if ddp.on else net

    keys = [args.setting] + (["F"] if args.setting == "H" else [])
    train = Shards(args.data, [args.setting])
    val = Shards(args.val, keys)
    if rank0:
        os.makedirs(args.out, exist_ok=True)
        val.load(val.new_names())
        with open(os.path.join(args.out, "args.json"), "w") as f:
            json.dump(dict(vars(args), world_size=ddp.world, in_channels=in_channels, threads=threads), f, indent=1)
    log = open(os.path.join(args.out, "log.jsonl"), "a") if rank0 else None

    def write_log(entry):
        if rank0:
            log.write(json.dumps(entry) + "\n")
            log.flush()

    def validate_and_keep():
        """Validation (rank 0), then last.pt and, when rank-1 (ties: TAR) is the
        best so far, best.pt. Every rank takes part: the checkpoint holds each
        rank's augmentation generator."""
        state["checkpoint_step"] = state["step"]   # on every rank: the final call depends on it
        rng = ddp.gather_objects(gen.get_state())
        if not rank0:
            return
        if not len(val):
            val.load(val.new_names())
        improved = False
        if len(val):
            report = validate(net, val, args.setting)
            epoch = state["epoch"] + state["epoch_pos"] / max(1, state.get("epoch_batches", 1))
            report.update(kind="val", step=state["step"], epoch=epoch, elapsed_s=state["elapsed"],
                          val_samples=len(val))
            write_log(report)
            say("val " + json.dumps(report))
            key = val_key(report, args.setting)
            if state["best"] is None or key > tuple(state["best"]):
                state["best"], improved = list(key), True
        else:
            say("no validation shards yet: last.pt only")
        ck = {"model": net.state_dict(), "head": head.state_dict(), "opt": opt.state_dict(),
              "state": state, "rng": rng, "args": vars(args),
              "meta": {"setting": args.setting, "in_channels": in_channels, "width": args.width,
                       "fc_dim": FC_DIM, "input_scale": args.input_scale, "classes": head.classes,
                       "map_size": train.shape(args.setting)[-1] if len(train) else None,
                       "world_size": ddp.world}}
        save(last, ck)
        if improved:
            save(best_path, ck)

    def progress(batch_i, batches):
        p = 0.0
        if args.steps:
            p = max(p, state["step"] / args.steps)
        if args.epochs:
            p = max(p, (state["epoch"] + batch_i / max(1, batches)) / args.epochs)
        if args.hours:
            p = max(p, state["elapsed"] / (args.hours * 3600.0))
        return p

    # Wall clock: rank 0's, broadcast, so that every rank stops at the same step.
    t0 = time.time() - state["elapsed"]
    clock = torch.zeros(1, dtype=torch.float64)
    tick, stats, done = time.time(), torch.zeros(3, dtype=torch.float64), False
    resume_shards = state["epoch_shards"]
    while not done:
        if resume_shards is not None:
            # Continue the interrupted epoch over the shards it had.
            if rank0:
                missing = [n for n in resume_shards if not os.path.exists(os.path.join(args.data, n))]
                if missing:
                    raise SystemExit(f"resume: {len(missing)} shards of the interrupted epoch are gone ({missing[0]})")
            train.load(resume_shards, strict=True)
            resume_shards = None
        else:
            sync_new_shards(train, ddp)
            state["epoch_pos"] = 0
        state["epoch_shards"] = list(train.names)
        if len(train) < args.batch:
            say(f"{len(train)} training samples, fewer than one batch of {args.batch}: waiting for shards")
            time.sleep(10)
            t0 += 10
            continue
        grow_classes(head, opt, max(head.classes, int(train.subject.max()) + 1), args.seed)
        batches = epoch_batches(len(train), state["epoch"], args.seed, ddp.rank, ddp.world, rank_batch)
        state["epoch_batches"] = batches.shape[0]
        for i in range(state["epoch_pos"], batches.shape[0]):
            clock[0] = time.time() - t0
            state["elapsed"] = float(ddp.broadcast_(clock)[0]) if args.hours else float(clock[0])
            p = progress(i, batches.shape[0])
            if p >= 1.0:
                done = True
                break
            lr = args.lr * (0.01 + 0.99 * 0.5 * (1 + math.cos(math.pi * p)))
            for g in opt.param_groups:
                g["lr"] = lr
            idx = batches[i]
            x, y = train.gather(args.setting, idx), train.subject[idx]
            if not args.no_augment:
                x = augment(x, gen, args.max_rotation, args.max_shift, args.occlusions, args.occlusion_side,
                            args.interp)
            loss, cos = head(train_net(x), y)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if ddp.on:   # DDP averages the network's gradients; the class weights' here
                dist.all_reduce(head.weight.grad)
                head.weight.grad /= ddp.world
            opt.step()
            state["step"] += 1
            state["epoch_pos"] = i + 1
            stats += torch.tensor([loss.item() * y.numel(), (cos.argmax(1) == y).sum().item(), y.numel()],
                                  dtype=torch.float64)
            if state["step"] % args.log_every == 0:
                ddp.sum_(stats)
                rate = stats[2].item() / (time.time() - tick)
                entry = {"kind": "train", "step": state["step"], "epoch": state["epoch"] + (i + 1) / batches.shape[0],
                         "loss": stats[0].item() / stats[2].item(), "acc": stats[1].item() / stats[2].item(),
                         "lr": lr, "samples_per_s": rate, "elapsed_s": state["elapsed"],
                         "classes": head.classes, "samples": len(train)}
                write_log(entry)
                say(f"step {state['step']}  epoch {entry['epoch']:.2f}  ({100 * p:.0f}%)  loss {entry['loss']:.3f}  "
                    f"acc {entry['acc']:.3f}  lr {lr:.2e}  {rate:.0f} samples/s  {head.classes} classes  "
                    f"{len(train)} samples  {state['elapsed'] / 60:.1f} min")
                tick, stats = time.time(), torch.zeros(3, dtype=torch.float64)
            if state["step"] % args.val_every == 0:
                t_val = time.time()
                validate_and_keep()
                tick += time.time() - t_val   # samples/s counts training time only
        else:
            state["epoch"] += 1
            state["epoch_pos"] = 0

    state["elapsed"] = time.time() - t0
    if state.get("checkpoint_step") != state["step"]:   # not done already at this step
        validate_and_keep()
    if args.debug_param_checksum:
        with open(os.path.join(args.out, f"param_checksum.rank{ddp.rank}.txt"), "w") as f:
            f.write(param_checksum([net, head]) + "\n")
    if rank0:
        size = train.shape(args.setting)[-1]
        say(f"export: /usr/bin/python3 train/export_nn.py --checkpoint {best_path} --embedding "
            f"--in-channels {in_channels} --width {args.width} --fc-dim {FC_DIM} --input-scale {args.input_scale} "
            f"--size {size} -o frnet_{args.setting}.sfnn")
        log.close()
    ddp.close()


if __name__ == "__main__":
    main()
