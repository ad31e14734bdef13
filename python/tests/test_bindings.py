"""The Python bindings against the protocol and their own promises."""
import threading

import numpy as np
import pytest

import sparseface as sf


@pytest.fixture(scope="module")
def synth():
    return sf.Synthesizer()


def test_generator_and_identity_test_vectors():
    assert sf.rng_outputs(1, 3) == [0xB3F2AF6D0FC710C5, 0x853B559647364CEA, 0x92F89756082A4514]
    w = sf.identity_weights(1_000_000)
    assert len(w) == 100
    np.testing.assert_allclose(w[:3], [2.051093847063896, -0.752540949247599, -0.599049115936198], atol=1e-12)
    assert sf.scan_seed(1_010_000, 0, 2) == 0x80000F6950000002


def test_pair_is_deterministic_per_seed_and_differs_between_seeds(synth):
    a = synth.registration_pair(7, map_size=64)
    b = synth.registration_pair(7, map_size=64)
    c = synth.registration_pair(8, map_size=64)
    for key in ("maps", "masks", "truth", "source_points", "target_points"):
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["truth"], c["truth"])


def test_pair_ground_truth_maps_source_onto_target(synth):
    p = synth.registration_pair(11, set="difficult", map_size=64)
    q, t, c = p["truth"][:4], p["truth"][4:], p["centroid"]
    w, x, y, z = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    clean = (p["source_flags"] & 3) == 0
    moved = (p["source_points"][clean] - c) @ r.T + t + c
    target = p["target_points"][(p["target_flags"] & 3) == 0]
    # Each moved point's nearest target point (sparse, ~3.75 mm apart) is close.
    d = np.sqrt(((moved[:, None, :] - target[None, :, :]) ** 2).sum(-1)).min(1)
    assert np.median(d) < 3.0
    assert abs(np.linalg.norm(q) - 1) < 1e-12 and q[0] >= 0


def test_maps_are_centred_on_the_target_centroid(synth):
    p = synth.registration_pair(3, map_size=128)
    target_mask = p["masks"][1].astype(bool)
    assert target_mask.mean() > 0.2
    for channel in (3, 4, 5):
        assert abs(p["maps"][channel][target_mask].mean()) < 10.0  # mm, about the centroid
    assert np.all(p["maps"][:3][:, ~p["masks"][0].astype(bool)] == 0)


def test_batch_equals_single_pairs(synth):
    batch = synth.registration_batch([1, 2, 3], map_size=32)
    assert batch["maps"].shape == (3, 6, 32, 32) and batch["maps"].dtype == np.float32
    for i, seed in enumerate([1, 2, 3]):
        single = synth.registration_pair(seed, map_size=32)
        np.testing.assert_array_equal(batch["maps"][i], single["maps"])
        np.testing.assert_array_equal(batch["truth"][i], single["truth"])


def test_threads_give_the_same_results(synth):
    seeds = list(range(20, 28))
    expected = {s: synth.registration_pair(s, map_size=32)["maps"] for s in seeds}
    got = {}

    def work(s):
        got[s] = synth.registration_pair(s, map_size=32)["maps"]

    threads = [threading.Thread(target=work, args=(s,)) for s in seeds]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for s in seeds:
        np.testing.assert_array_equal(got[s], expected[s])


def test_sequence_has_six_frames_of_about_1000_points(synth):
    seq = synth.sequence(1_000_000)
    assert len(seq["points"]) == 6
    assert all(700 < len(p) < 1300 for p in seq["points"])
    np.testing.assert_array_equal(seq["poses"][0], [1, 0, 0, 0, 0, 0, 0])


def test_recognition_sets_have_the_protocol_counts():
    for name, gallery, probes, identities in (("B", 105, 2795, 105), ("C", 123, 3432, 123), ("U", 122, 627, 143)):
        s = sf.recognition_set(name)
        assert (len(s["gallery"]), len(s["probes"]), s["identities"]) == (gallery, probes, identities)


def test_occluder_hides_part_of_the_face(synth):
    entry = {"identity_seed": 2_000_000, "scan": 1}
    plain = synth.recognition_scan(entry, map_size=64)
    hand = synth.recognition_scan(dict(entry, occluder="hand_mouth"), map_size=64)
    # The hand is in front of the face: the nearest points come closer to the sensor.
    assert hand["dense_points"][:, 2].min() < plain["dense_points"][:, 2].min() - 5.0


def test_bad_arguments_raise_clear_errors(synth):
    with pytest.raises(ValueError, match="standard"):
        synth.registration_pair(1, set="hard")
    with pytest.raises(RuntimeError, match="face model"):
        sf.Synthesizer(facemodel="/nonexistent")


def test_recognition_inputs_in_every_setting(synth):
    inputs = sf.RecognitionInputs(synth, map_size=64)
    entry = sf.recognition_training_set(100_000, 1, 3)["probes"][0]
    d = inputs.inputs(entry)
    assert d["F"].shape == d["H"].shape == d["L"].shape == (1, 64, 64)
    assert d["S"].shape == (6, 64, 64)
    assert d["fused"] and d["trusted"] >= 3
    # Heights: the nose tip near 1, no data 0; a fused burst covers more of the
    # face than its reference frame alone measures, and about what the dense scan does.
    for k in ("F", "H", "L"):
        assert 0.9 < d[k].max() < 1.3 and d[k].min() == 0.0
    assert abs((d["F"] > 0).mean() - (d["H"] > 0).mean()) < 0.1
    # Deterministic per entry, different between identities.
    again = inputs.inputs(entry)
    assert np.array_equal(d["F"], again["F"]) and np.array_equal(d["S"], again["S"])
    other = inputs.inputs(sf.recognition_training_set(100_001, 1, 3)["probes"][0])
    assert not np.array_equal(d["H"], other["H"])
    with pytest.raises(RuntimeError):
        sf.RecognitionInputs(synth, canonical_face="/nonexistent.ply")
