"""The shard writing that train/make_*_data.py share: which shards of an
identity range are still to write, a refusal of test seeds, atomic files and
a worker pool with progress on stderr.

A shard is the identities first .. first + count - 1, written as
OUT/shard_<first>.npz; a rerun skips the shards already there, and a file
appears only when complete (written under a temporary name, then renamed), so
training can read a directory that is still being filled.
"""
import multiprocessing as mp
import os
import sys
import time

import numpy as np

# PROTOCOLS.md: training seeds 0..99,999, validation 100,000..199,999, test
# seeds from 1,000,000 on.
TEST_SEEDS_START = 1_000_000


def pending_shards(out, first_identity, identities, per_shard):
    """(first, count, path) of every shard not yet written; exits when the
    range reaches the test seeds."""
    last = first_identity + identities - 1
    if last >= TEST_SEEDS_START:
        sys.exit(f"identity seeds up to {last} reach the test seeds (1,000,000 and up): refused")
    os.makedirs(out, exist_ok=True)
    jobs = []
    for first in range(first_identity, first_identity + identities, per_shard):
        count = min(per_shard, first_identity + identities - first)
        path = os.path.join(out, f"shard_{first:07d}")
        if not os.path.exists(path + ".npz"):
            jobs.append((first, count, path))
    return jobs


def save_shard(path, **arrays):
    tmp = path + ".partial.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, path + ".npz")


def write_shards(out, jobs, make_shard, workers, initializer, initargs):
    """Runs make_shard(job) on a pool; each returns (path, samples)."""
    start, done, samples = time.time(), 0, 0
    print(f"{len(jobs)} shards to write into {out}", file=sys.stderr, flush=True)
    with mp.Pool(workers, initializer=initializer, initargs=initargs) as pool:
        for path, n in pool.imap_unordered(make_shard, jobs):
            done, samples = done + 1, samples + n
            el = time.time() - start
            print(f"[{done}/{len(jobs)}] {os.path.basename(path)}  {samples} samples, {el:.0f} s, "
                  f"{samples / el:.1f} samples/s, eta {el / done * (len(jobs) - done):.0f} s", file=sys.stderr,
                  flush=True)
