#!/usr/bin/python3
"""Writes DRNet training or validation data as shards of numpy arrays.

For each identity seed three samples: its standard pair, its difficult pair
(PROTOCOLS.md's pose draws, applied to training or validation identities),
and a second-pass sample: the source of one of the two pairs moved by its
true transform followed by a small random error, so the network also learns
the residuals it sees in its second pass (the paper's Ours*). The random error
comes from a numpy generator seeded by the identity seed, so the data is the
same on every run.

Shard k holds identities first + k * shard .. : maps (n, 6, S, S) float16 in
mm about the target centroid (source x, y, z, target x, y, z), truth (n, 7)
float32 = (qw, qx, qy, qz, tx, ty, tz) in the protocol's frame, kind (n,)
int8 = 0 standard, 1 difficult, 2 second pass. Shards are written as
train/shards.py says (atomically; a rerun skips the shards already there).

Never give it test seeds (1,000,000 and up): training 0..99,999, validation
100,000..199,999.
"""
import argparse

import numpy as np

from shards import pending_shards, save_shard, write_shards


def quat_matrix(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def second_pass_sample(sf, pair, rng, size, extent, max_deg, sigma_deg, sigma_mm):
    """Source moved by truth then by a random error E about the centroid c;
    the residual truth is E^-1: q = q_e^-1, t = -R_e^-1 t_e."""
    c = pair["centroid"].astype(np.float64)
    q, t = pair["truth"][:4], pair["truth"][4:]
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.radians(min(abs(rng.normal(0.0, sigma_deg)), max_deg))
    qe = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
    te = rng.normal(0.0, sigma_mm, size=3)
    src = pair["source_points"].astype(np.float64) - c
    moved = (quat_matrix(qe) @ (quat_matrix(q) @ src.T + t[:, None]) + te[:, None]).T + c
    smap, _ = sf.coordinate_map(moved.astype(np.float32), c.astype(np.float32), size, extent)
    maps = np.concatenate([smap, pair["maps"][3:]], axis=0)
    q_res = np.array([qe[0], -qe[1], -qe[2], -qe[3]])
    t_res = -(quat_matrix(q_res) @ te)
    return maps, np.concatenate([q_res, t_res])


def make_shard(job):
    first, count, path, args = job
    import sparseface as sf
    synth = make_shard.synth
    n = 3 * count
    maps = np.zeros((n, 6, args.map_size, args.map_size), np.float16)
    truth = np.zeros((n, 7), np.float32)
    kind = np.zeros(n, np.int8)
    for i in range(count):
        seed = first + i
        rng = np.random.default_rng(seed)
        pairs = [synth.registration_pair(seed, s, args.map_size, args.map_extent) for s in ("standard", "difficult")]
        for k, p in enumerate(pairs):
            maps[3 * i + k] = p["maps"]
            truth[3 * i + k] = p["truth"]
            kind[3 * i + k] = k
        m, tr = second_pass_sample(sf, pairs[seed % 2], rng, args.map_size, args.map_extent,
                                   args.refine_max_deg, args.refine_sigma_deg, args.refine_sigma_mm)
        maps[3 * i + 2], truth[3 * i + 2], kind[3 * i + 2] = m, tr, 2
    save_shard(path, maps=maps, truth=truth, kind=kind, first_identity=first, identities=count)
    return path, n


def init_worker(facemodel):
    import sparseface as sf
    make_shard.synth = sf.Synthesizer(facemodel)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--first-identity", type=int, default=0)
    ap.add_argument("--identities", type=int, default=60000)
    ap.add_argument("--shard", type=int, default=500, help="identities per shard")
    ap.add_argument("--map-size", type=int, default=64)
    ap.add_argument("--map-extent", type=float, default=200.0)
    ap.add_argument("--refine-sigma-deg", type=float, default=4.0)
    ap.add_argument("--refine-max-deg", type=float, default=15.0)
    ap.add_argument("--refine-sigma-mm", type=float, default=2.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--facemodel", default=None)
    args = ap.parse_args()
    jobs = [job + (args,) for job in pending_shards(args.out, args.first_identity, args.identities, args.shard)]
    write_shards(args.out, jobs, make_shard, args.workers, init_worker, (args.facemodel,))

if __name__ == "__main__":
    main()
