#!/usr/bin/python3
"""Trains DRNet: source and target coordinate maps (6 channels) in, the rigid
transform between them out (qw, qx, qy, qz, tx, ty, tz in the protocol's
frame about the target centroid).

Loss (the paper's): ||t_g - t_p|| + alpha ||q_g - q_p||, q_p normalised to unit
length, alpha 500 raised to 10,000 once the running mean of ||q_g - q_p||^2
falls below 1e-4. q and -q are one rotation: the quaternion term takes the
nearer of q_g and -q_g. Ablation losses (Table 3): --loss axis-angle-l1,
axis-angle-l2, quaternion-l1 (the same translation term; the rotation term
on the axis-angle vector in radians, or the L1 norm of the quaternion
difference, each scaled by the same alpha schedule).

The schedule is set in wall-clock time (--hours) because this machine's speed
varies (or in steps, --steps, for runs that must match each other): the learning rate follows a cosine from --lr to 1% of it over the
budget. Validation (--val, validation seeds only) runs every --val-every
steps; the checkpoint with the lowest validation score (mean rotation error in
degrees + mean translation error in mm over all validation samples) is kept
as best.pt, the newest as last.pt; --resume continues from last.pt.
Progress goes to stderr and, as JSON lines, to <out>/log.jsonl.
"""
import argparse
import glob
import json
import math
import os
import random
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import nets  # noqa: E402

T_SCALE = 10.0  # the head predicts translation / 10 mm; folded into the head at export


def load_shards(directory, have):
    """Shards not yet loaded, as (maps float16 tensor, truth float32, kind)."""
    out = []
    for path in sorted(glob.glob(os.path.join(directory, "shard_*.npz"))):
        if path in have or path.endswith(".partial.npz"):
            continue
        d = np.load(path)
        out.append((path, torch.from_numpy(d["maps"]), torch.from_numpy(d["truth"]), torch.from_numpy(d["kind"])))
    return out


def split_outputs(out):
    q = out[:, :4]
    q = q / q.norm(dim=1, keepdim=True).clamp_min(1e-8)
    return q, out[:, 4:] * T_SCALE


def quat_to_axis_angle(q):
    q = torch.where(q[:, :1] < 0, -q, q)
    s = q[:, 1:].norm(dim=1, keepdim=True)
    angle = 2 * torch.atan2(s, q[:, :1])
    return q[:, 1:] * (angle / s.clamp_min(1e-8))


def loss_terms(out, truth, kind):
    q_p, t_p = split_outputs(out)
    q_g, t_g = truth[:, :4], truth[:, 4:]
    t_term = (t_g - t_p).norm(dim=1)
    if kind == "paper":
        d = torch.minimum((q_g - q_p).norm(dim=1), (q_g + q_p).norm(dim=1))
        r_term, sq = d, d.detach() ** 2
    elif kind == "quaternion-l1":
        d = torch.minimum((q_g - q_p).abs().sum(1), (q_g + q_p).abs().sum(1))
        r_term, sq = d, torch.minimum(((q_g - q_p) ** 2).sum(1), ((q_g + q_p) ** 2).sum(1)).detach()
    else:
        a_p, a_g = quat_to_axis_angle(q_p), quat_to_axis_angle(q_g)
        diff = a_g - a_p
        r_term = diff.abs().sum(1) if kind == "axis-angle-l1" else diff.norm(dim=1)
        sq = torch.minimum(((q_g - q_p) ** 2).sum(1), ((q_g + q_p) ** 2).sum(1)).detach()
    return t_term, r_term, sq


def rotation_error_deg(q_p, q_g):
    dot = (q_p * q_g).sum(1).abs().clamp(max=1.0)
    return torch.rad2deg(2 * torch.acos(dot))


@torch.no_grad()
def validate(model, val, batch=256):
    model.eval()
    rot, trans, kinds = [], [], []
    for _, maps, truth, kind in val:
        for i in range(0, maps.shape[0], batch):
            q_p, t_p = split_outputs(model(maps[i:i + batch].float()))
            rot.append(rotation_error_deg(q_p, truth[i:i + batch, :4]))
            trans.append((t_p - truth[i:i + batch, 4:]).norm(dim=1))
            kinds.append(kind[i:i + batch])
    model.train()
    rot, trans, kinds = torch.cat(rot), torch.cat(trans), torch.cat(kinds)
    report = {}
    for k, name in enumerate(["standard", "difficult", "second_pass"]):
        m = kinds == k
        if m.any():
            report[name] = {"rot_mean_deg": rot[m].mean().item(), "rot_median_deg": rot[m].median().item(),
                            "trans_mean_mm": trans[m].mean().item(),
                            "fail_share": ((rot[m] > 5) | (trans[m] > 5)).float().mean().item()}
    report["score"] = rot.mean().item() + trans.mean().item()
    return report


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="training shards (train/make_registration_data.py)")
    ap.add_argument("--val", required=True, help="validation shards (validation seeds only)")
    ap.add_argument("--out", required=True, help="checkpoint directory")
    ap.add_argument("--width", type=int, default=32, help="ResNet-18 width: 32 ships, 64 is the paper's")
    ap.add_argument("--loss", default="paper", choices=["paper", "axis-angle-l1", "axis-angle-l2", "quaternion-l1"])
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--weight-decay", type=float, default=5e-5)
    ap.add_argument("--alpha-start", type=float, default=500.0)
    ap.add_argument("--alpha-end", type=float, default=10000.0)
    ap.add_argument("--alpha-switch", type=float, default=1e-4, help="raise alpha once mean ||dq||^2 is below this")
    ap.add_argument("--hours", type=float, default=1.5, help="wall-clock training budget")
    ap.add_argument("--steps", type=int, default=0,
                    help="a budget in steps instead of time (the same schedule for runs that share a machine)")
    ap.add_argument("--val-every", type=int, default=500)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--resume", action="store_true")
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    random.seed(args.seed)
    os.makedirs(args.out, exist_ok=True)
    model = nets.ResNet18(in_channels=6, width=args.width, fc_dim=512, outputs=7, input_scale=1.0 / 50.0)
    with torch.no_grad():  # start at the identity rotation
        model.head.weight.mul_(0.01)
        model.head.bias.zero_()
        model.head.bias[0] = 1.0
    opt = torch.optim.Adam(model.parameters(), lr=args.lr, weight_decay=args.weight_decay)
    state = {"step": 0, "elapsed": 0.0, "alpha": args.alpha_start, "best": math.inf, "sq_avg": 1.0}
    last = os.path.join(args.out, "last.pt")
    if args.resume and os.path.exists(last):
        ck = torch.load(last)
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["opt"])
        state = ck["state"]
        print(f"resumed at step {state['step']}, {state['elapsed'] / 3600:.2f} h", file=sys.stderr)
    val = load_shards(args.val, set())
    train, loaded = [], set()
    log = open(os.path.join(args.out, "log.jsonl"), "a")
    budget = args.hours * 3600.0
    t0, tick, losses = time.time() - state["elapsed"], time.time(), []
    while True:
        fresh = load_shards(args.data, loaded)
        for f in fresh:
            loaded.add(f[0])
        train += fresh
        if not train:
            time.sleep(10)
            t0 += 10
            continue
        # One pass over the shards loaded so far, in random batches.
        order = [(s, i) for s in range(len(train)) for i in range(0, train[s][1].shape[0] - args.batch + 1, args.batch)]
        random.shuffle(order)
        for s, i in order:
            elapsed = time.time() - t0
            progress = state["step"] / args.steps if args.steps else elapsed / budget
            if progress >= 1.0:
                break
            perm = torch.randint(0, train[s][1].shape[0], (args.batch,))
            maps, truth = train[s][1][perm].float(), train[s][2][perm]
            for g in opt.param_groups:
                g["lr"] = args.lr * (0.01 + 0.99 * 0.5 * (1 + math.cos(math.pi * progress)))
            t_term, r_term, sq = loss_terms(model(maps), truth, args.loss)
            loss = (t_term + state["alpha"] * r_term).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            state["sq_avg"] = 0.98 * state["sq_avg"] + 0.02 * sq.mean().item()
            if state["alpha"] < args.alpha_end and state["sq_avg"] < args.alpha_switch:
                state["alpha"] = args.alpha_end
                print(f"step {state['step']}: alpha -> {args.alpha_end}", file=sys.stderr, flush=True)
            state["step"] += 1
            losses.append((t_term.mean().item(), r_term.mean().item()))
            if state["step"] % 50 == 0:
                tm, rm = np.mean(losses, axis=0)
                rate = 50 * args.batch / (time.time() - tick)
                tick, losses = time.time(), []
                print(f"step {state['step']}  {elapsed / 60:.1f} min ({100 * progress:.0f}%)  t {tm:.2f} mm  "
                      f"q {rm:.4f}  alpha {state['alpha']:.0f}  {rate:.0f} samples/s  "
                      f"{sum(t[1].shape[0] for t in train)} samples", file=sys.stderr, flush=True)
            if state["step"] % args.val_every == 0:
                state["elapsed"] = time.time() - t0
                report = validate(model, val)
                report.update(step=state["step"], elapsed_s=state["elapsed"], alpha=state["alpha"])
                log.write(json.dumps(report) + "\n")
                log.flush()
                print("val " + json.dumps(report), file=sys.stderr, flush=True)
                ck = {"model": model.state_dict(), "opt": opt.state_dict(), "state": state, "args": vars(args)}
                torch.save(ck, last + ".tmp")
                os.replace(last + ".tmp", last)
                if report["score"] < state["best"]:
                    state["best"] = report["score"]
                    torch.save(ck, os.path.join(args.out, "best.pt"))
            if fresh_ready(args.data, loaded) and random.random() < 0.002:
                break  # pick up new shards soon after they appear
        if (state["step"] >= args.steps) if args.steps else (time.time() - t0 >= budget):
            break
    state["elapsed"] = time.time() - t0
    report = validate(model, val)
    report.update(step=state["step"], elapsed_s=state["elapsed"], alpha=state["alpha"], final=True)
    log.write(json.dumps(report) + "\n")
    print("final " + json.dumps(report), file=sys.stderr, flush=True)
    ck = {"model": model.state_dict(), "opt": opt.state_dict(), "state": state, "args": vars(args)}
    torch.save(ck, last)
    if report["score"] < state["best"]:
        torch.save(ck, os.path.join(args.out, "best.pt"))


def fresh_ready(directory, loaded):
    return any(p not in loaded for p in glob.glob(os.path.join(directory, "shard_*[0-9].npz")))


if __name__ == "__main__":
    main()
