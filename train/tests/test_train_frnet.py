"""Tests of train/train_frnet.py on a tiny fake recognition set.

Run from the repository root:
  /usr/bin/python3 -m unittest discover -s train/tests

The fake set has a few subjects, each a distinct smooth random height map
inside a disk (no data outside it) with fresh noise per scan, in the shard
format of train/make_recognition_data.py, so that a small network can learn
to tell them apart within a few dozen steps.
"""
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

TRAIN_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, TRAIN_DIR)
import nets  # noqa: E402
import train_frnet  # noqa: E402

SCRIPT = os.path.join(TRAIN_DIR, "train_frnet.py")
EXPORT = os.path.join(TRAIN_DIR, "export_nn.py")
SIZE = 32
WIDTH = 8


def subject_pattern(rng, size):
    """A smooth random height field (0.4..1.2) inside a centred disk, 0 outside."""
    coarse = rng.uniform(0.0, 1.0, (6, 6))
    t = torch.from_numpy(coarse)[None, None]
    fine = torch.nn.functional.interpolate(t, size=(size, size), mode="bicubic", align_corners=False)[0, 0].numpy()
    yy, xx = np.mgrid[:size, :size] - (size - 1) / 2.0
    disk = (xx ** 2 + yy ** 2) <= (0.42 * size) ** 2
    return np.where(disk, 0.4 + 0.8 * np.clip(fine, 0, 1), 0.0), disk


def write_shard(path, first_subject, subjects, scans, size, seed):
    """One shard: `subjects` subjects (indices from first_subject) x `scans` scans."""
    rng = np.random.default_rng(seed)
    f, h, l, s, subj, scan = [], [], [], [], [], []
    for k in range(subjects):
        base, disk = subject_pattern(rng, size)
        for j in range(scans):
            def noisy(sigma):
                return np.where(disk, base + rng.normal(0, sigma, base.shape), 0.0)
            h.append(noisy(0.02)[None])
            f.append(noisy(0.04)[None])
            sparse = [np.where(rng.uniform(size=base.shape) < 0.5, noisy(0.06), 0.0) for _ in range(6)]
            l.append(sparse[0][None])
            s.append(np.stack(sparse))
            subj.append(first_subject + k)
            scan.append(j)
    np.savez(path, F=np.array(f, np.float16), H=np.array(h, np.float16), L=np.array(l, np.float16),
             S=np.array(s, np.float16), subject=np.array(subj, np.int32), scan=np.array(scan, np.int32),
             identity_seed=np.array(subj, np.int64) + seed * 1000)


def read_log(out):
    with open(os.path.join(out, "log.jsonl")) as f:
        return [json.loads(line) for line in f]


def run(cmd, timeout=120, env=None):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    if r.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {r.returncode}\n--- stderr:\n{r.stderr[-4000:]}")
    return r


class FakeData:
    """8 training subjects x 4 scans (two shards and a .partial.npz that must be
    ignored), 4 validation subjects x 4 scans."""

    def __init__(self, root):
        self.train, self.val = os.path.join(root, "train"), os.path.join(root, "val")
        os.makedirs(self.train)
        os.makedirs(self.val)
        write_shard(os.path.join(self.train, "shard_0000.npz"), 0, 4, 4, SIZE, seed=1)
        write_shard(os.path.join(self.train, "shard_0001.npz"), 4, 4, 4, SIZE, seed=2)
        with open(os.path.join(self.train, "shard_0002.partial.npz"), "wb") as f:
            f.write(b"not a finished shard")
        write_shard(os.path.join(self.val, "shard_0000.npz"), 0, 4, 4, SIZE, seed=3)

    def args(self, out, setting="H", *extra):
        return ["--data", self.train, "--val", self.val, "--setting", setting, "--out", out,
                "--width", str(WIDTH), "--batch", "16", "--threads", "1", *extra]


class UnitTests(unittest.TestCase):
    def test_metrics_of_separated_embeddings(self):
        # Two subjects, gallery + 2 probes each; embeddings exactly per subject.
        emb = torch.nn.functional.normalize(torch.tensor([[1.0, 0.0]] * 3 + [[0.0, 1.0]] * 3), dim=1)
        subject = torch.tensor([0, 0, 0, 1, 1, 1])
        scan = torch.tensor([0, 1, 2, 0, 1, 2])
        r = train_frnet.recognition_metrics(emb, subject, scan)
        self.assertEqual((r["rank1"], r["tar_at_far"], r["eer"]), (1.0, 1.0, 0.0))
        self.assertEqual((r["probes"], r["gallery"], r["genuine_pairs"], r["impostor_pairs"]), (4, 2, 4, 4))
        # Swapped gallery embeddings: every probe matches the wrong subject.
        r = train_frnet.recognition_metrics(emb[[3, 1, 2, 0, 4, 5]], subject, scan)
        self.assertEqual((r["rank1"], r["tar_at_far"], r["eer"]), (0.0, 0.0, 1.0))

    def test_augment_keeps_no_data_and_moves_channels_together(self):
        gen = torch.Generator().manual_seed(0)
        base, disk = subject_pattern(np.random.default_rng(0), SIZE)
        x = torch.from_numpy(np.stack([base] * 6)).float()[None].repeat(4, 1, 1, 1)
        y = train_frnet.augment(x, gen)
        self.assertEqual(y.shape, x.shape)
        # Identical channels stay identical (one transform per sample).
        self.assertTrue(torch.equal(y, y[:, :1].expand_as(y)))
        # No value below the face's minimum except exact zeros: no ramp into no-data.
        nonzero = y[y != 0]
        self.assertGreaterEqual(nonzero.min().item(), 0.4 - 1e-5)
        # Occlusion patches (inside the disk) and the map outside the disk are 0.
        self.assertTrue(((y == 0).flatten(1).sum(1) > (~torch.from_numpy(disk)).sum() * 6 * 0.5).all())
        # Seeded: the same generator state gives the same batch.
        self.assertTrue(torch.equal(train_frnet.augment(x, torch.Generator().manual_seed(0)),
                                    train_frnet.augment(x, torch.Generator().manual_seed(0))))

    def test_grow_classes_keeps_weights_and_adam_state(self):
        head = train_frnet.AMSoftmax(16, 3, 30.0, 0.35, seed=0)
        other = torch.nn.Parameter(torch.zeros(2))
        opt = torch.optim.Adam([other, head.weight], lr=1e-3)
        emb = torch.nn.functional.normalize(torch.randn(4, 16), dim=1)
        loss, _ = head(emb, torch.tensor([0, 1, 2, 0]))
        loss.backward()
        opt.step()
        before, moment = head.weight.detach().clone(), opt.state[head.weight]["exp_avg"].clone()
        train_frnet.grow_classes(head, opt, 5, seed=0)
        self.assertEqual(tuple(head.weight.shape), (16, 5))
        self.assertTrue(torch.equal(head.weight[:, :3].detach(), before))
        self.assertIs(opt.param_groups[0]["params"][1], head.weight)
        st = opt.state[head.weight]
        self.assertTrue(torch.equal(st["exp_avg"][:, :3], moment))
        self.assertTrue(torch.equal(st["exp_avg"][:, 3:], torch.zeros(16, 2)))
        self.assertTrue(torch.allclose(st["exp_avg_sq"][:, 3:], st["exp_avg_sq"][:, :3].mean(1, keepdim=True)))
        opt.zero_grad()
        loss, _ = head(emb, torch.tensor([3, 4, 2, 0]))
        loss.backward()
        opt.step()   # the grown parameter trains


def have_matplotlib():
    return importlib.util.find_spec("matplotlib") is not None


class PlotTest(unittest.TestCase):
    @unittest.skipUnless(have_matplotlib(), "matplotlib is not installed")
    def test_plot_of_a_log(self):
        with tempfile.TemporaryDirectory() as tmp:
            log = os.path.join(tmp, "log.jsonl")
            metrics = {"rank1": 0.5, "tar_at_far": 0.25, "eer": 0.1}
            with open(log, "w") as f:
                for step in (10, 20, 20, 30):   # 20 twice, as after a resume
                    f.write(json.dumps({"kind": "train", "step": step, "loss": 10.0 / step}) + "\n")
                    f.write(json.dumps({"kind": "val", "step": step, "H": metrics, "Hf": metrics}) + "\n")
            png = os.path.join(tmp, "plot.png")
            run([sys.executable, os.path.join(TRAIN_DIR, "plot_frnet.py"), log, "-o", png])
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")


class ScriptTests(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="test_train_frnet_")
        cls.data = FakeData(cls.tmp.name)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_single_process_train_resume_export(self):
        out = os.path.join(self.tmp.name, "single")
        run([sys.executable, SCRIPT, *self.data.args(out, "H", "--steps", "60", "--val-every", "20",
                                                      "--log-every", "1")])
        for name in ("log.jsonl", "args.json", "best.pt", "last.pt"):
            self.assertTrue(os.path.exists(os.path.join(out, name)), name)
        rows = read_log(out)
        losses = [r["loss"] for r in rows if r["kind"] == "train"]
        self.assertEqual(len(losses), 60)
        # With augmentation and the margin the loss falls slowly on this set;
        # a tenth over the run is far outside the step-to-step noise.
        self.assertLess(np.mean(losses[-10:]), 0.9 * np.mean(losses[:10]), losses)
        self.assertTrue(all(r["classes"] == 8 and r["samples"] == 32 for r in rows if r["kind"] == "train"))
        vals = [r for r in rows if r["kind"] == "val"]
        self.assertEqual([r["step"] for r in vals], [20, 40, 60])
        for r in vals:
            for setting in ("H", "Hf"):
                m = r[setting]
                self.assertEqual((m["probes"], m["gallery"]), (12, 4))
                self.assertTrue(0 <= m["rank1"] <= 1 and 0 <= m["tar_at_far"] <= 1 and 0 <= m["eer"] <= 1)
        last = torch.load(os.path.join(out, "last.pt"))
        self.assertEqual(last["state"]["step"], 60)
        best = torch.load(os.path.join(out, "best.pt"))
        best_rank1 = max(r["H"]["rank1"] for r in vals)
        self.assertEqual(best["state"]["best"][0], best_rank1)

        # The state dict loads into the network export_nn.py builds.
        net = nets.ResNet18(in_channels=1, width=WIDTH, fc_dim=512, embedding=True)
        net.load_state_dict(best["model"])

        # --resume continues at step 60 up to the new budget.
        r = run([sys.executable, SCRIPT, *self.data.args(out, "H", "--steps", "70", "--val-every", "10",
                                                          "--log-every", "1", "--resume")])
        self.assertIn("resumed at step 60", r.stderr)
        rows = read_log(out)
        steps = [r["step"] for r in rows if r["kind"] == "train"]
        self.assertEqual(steps, list(range(1, 71)))
        self.assertEqual(torch.load(os.path.join(out, "last.pt"))["state"]["step"], 70)

        # train/export_nn.py (pure Python) accepts the checkpoint.
        model = os.path.join(out, "frnet.sfnn")
        run([sys.executable, EXPORT, "--checkpoint", os.path.join(out, "best.pt"), "--embedding",
             "--in-channels", "1", "--width", str(WIDTH), "--size", str(SIZE), "-o", model])
        with open(model, "rb") as f:
            self.assertEqual(f.read(8), b"SPFNNET\0")

    def test_torchrun_two_ranks(self):
        out = os.path.join(self.tmp.name, "ddp")
        env = dict(os.environ, OMP_NUM_THREADS="1")
        # --redirects/--tee: Debian's torch 1.13 cannot parse their defaults on
        # Python 3.11 (see train_frnet.py's docstring); these leave rank 1 alone
        # and tee rank 0's stdout, which the script does not use.
        run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
             "--redirects", "0:1", "--tee", "0:1", SCRIPT,
             *self.data.args(out, "S", "--steps", "6", "--val-every", "3", "--log-every", "2",
                             "--debug-param-checksum")], timeout=150, env=env)
        self.assertTrue(os.path.exists(os.path.join(out, "last.pt")))
        self.assertTrue(os.path.exists(os.path.join(out, "best.pt")))
        sums = []
        for rank in (0, 1):
            with open(os.path.join(out, f"param_checksum.rank{rank}.txt")) as f:
                sums.append(f.read().strip())
        self.assertEqual(len(sums[0]), 64)
        self.assertEqual(sums[0], sums[1])
        last = torch.load(os.path.join(out, "last.pt"))
        self.assertEqual((last["state"]["step"], last["meta"]["world_size"], len(last["rng"])), (6, 2, 2))
        with open(os.path.join(out, "args.json")) as f:
            self.assertEqual(json.load(f)["world_size"], 2)
        train_rows = [r for r in read_log(out) if r["kind"] == "train"]
        self.assertEqual([r["step"] for r in train_rows], [2, 4, 6])
        self.assertTrue(all(math.isfinite(r["loss"]) for r in train_rows))


if __name__ == "__main__":
    unittest.main()
