"""MBON readout variants: bilateral, opponent and scanning MBONs (an MBON with steering=scan),
denser views, their capacity statistics, and the start-up checks of their settings."""

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from mbnav import theory
from mbnav.experiment import CONF_DIR, build_model, build_steering, run
from mbnav.models import (
    MBON,
    BilateralMBON,
    FlyHash,
    MushroomBody,
    OpponentMBON,
    PerfectMemory,
)
from mbnav.models.protocols import readout_inputs
from mbnav.models.readout_capacity import capacity_stats
from mbnav.nav import Noise, Vision, get_route, run_trial, train
from mbnav.nav.scanning import ScanSteering
from mbnav.nav.training import teach
from mbnav.sim import Simulation

torch.set_num_threads(1)


def codes(rng, b, n, k):
    out = np.zeros((b, n), bool)
    for row in out:
        row[rng.choice(n, k, replace=False)] = True
    return out


def test_bilateral_each_eye_its_own_mbon():
    rng = np.random.default_rng(0)
    left, right = codes(rng, 3, 200, 20), codes(rng, 3, 200, 20)
    b = BilateralMBON(200)
    b.learn(left, right)
    ml, mr = MBON(200), MBON(200)
    ml.learn(left)
    mr.learn(right)
    q = codes(rng, 4, 200, 20)
    q[0], q[1] = left[1], right[2]
    d = b.novelty(q).numpy()
    np.testing.assert_array_equal(d[0::2], ml.novelty(q[0::2]).numpy())
    np.testing.assert_array_equal(d[1::2], mr.novelty(q[1::2]).numpy())
    assert d[0] == 0 and d[1] == 0
    assert b.size_bits() == 400 and b.n_learned == 3
    with pytest.raises(ValueError, match=r"^codes\.shape=\(3, 200\) is invalid"):
        b.novelty(q[:3])


def test_opponent_is_the_shifted_difference():
    rng = np.random.default_rng(1)
    att, rep = codes(rng, 4, 300, 30), codes(rng, 6, 300, 30)
    o = OpponentMBON(300, learning_rate=0.5)
    o.learn(att, rep[:3], rep[3:])
    a, r = MBON(300, 0.5), MBON(300, 0.5)
    a.learn(att)
    r.learn(rep)
    q = codes(rng, 5, 300, 30)
    q[0], q[1] = att[0], rep[4]
    want = a.novelty(q).numpy() - r.novelty(q).numpy()
    d = o.novelty(q).numpy()
    np.testing.assert_allclose(d, want, rtol=1e-6)
    assert (d >= -30).all() and (d <= 30).all() and d[0] < d[1]
    assert o.size_bits() == 2 * 32 * 300 and o.inputs[1] == ("middle", 45.0)


@pytest.mark.parametrize("make, match", [
    (lambda: BilateralMBON(10, learning_rate=0.0), r"^learning_rate=0\.0 is invalid"),
    (lambda: OpponentMBON(10, learning_rate=1.5), r"^learning_rate=1\.5 is invalid"),
    (lambda: OpponentMBON(10, turn_deg=0.0), r"^turn_deg=0\.0 is invalid"),
])
def test_variant_bad_settings(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_signed_novelties_steer_toward_the_lower():
    from mbnav.nav import steer
    assert steer(-3.0, 1.0, alpha=2.0) == pytest.approx(2.0 * 4.0 / 4.0)   # left repulsive-free
    assert steer(1.0, -1.0, alpha=1.0) == pytest.approx(-1.0)
    assert steer(2.0, 6.0, alpha=1.0) == pytest.approx(0.5)               # unchanged for d >= 0


def make_cfg(overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=list(overrides))


@pytest.mark.parametrize("overrides, match", [
    (["readout=mbon_scan", "steering.arc_deg=180"],
     r"^steering\.arc_deg=180(\.0)? is invalid: must be a finite number in \(0(\.0)?, 180(\.0)?\)"),
    (["readout=mbon_scan", "steering.samples=0"], r"^steering\.samples=0 is invalid"),
    (["steering=scan", "steering.every=0"], r"^steering\.every=0 is invalid"),
    (["steering.alpha=-1"], r"^steering\.alpha=-1\.0 is invalid"),
    (["readout=mbon_opponent", "readout.turn_deg=-5"], r"^readout\.turn_deg=-5 is invalid"),
    (["readout=mbon_bilateral", "readout.learning_rate=2"],
     r"^readout\.learning_rate=2 is invalid"),
])
def test_config_errors_name_the_key(overrides, match):
    cfg = make_cfg(["encoder.n_kc=100", *overrides])
    with pytest.raises(ValueError, match=match):
        build_model(cfg, 726, 0)
        build_steering(cfg)


def test_mbon_scan_is_a_plain_mbon_that_scans():
    """readout=mbon_scan spells readout=mbon steering=scan; the scan keys are steering's."""
    from omegaconf import OmegaConf

    scan = make_cfg(["readout=mbon_scan"])
    plain = make_cfg(["readout=mbon", "steering=scan"])
    assert OmegaConf.to_container(scan) == OmegaConf.to_container(plain)
    assert OmegaConf.to_container(scan.steering) == {
        "_target_": "mbnav.nav.ScanSteering", "every": 5, "arc_deg": 60.0, "samples": 7}
    assert type(build_model(scan, 726, 0).readout) is MBON
    policy = build_steering(make_cfg(["readout=mbon_scan", "steering.every=3"]))
    assert (type(policy), policy.every, policy.arc_deg, policy.samples) == (ScanSteering, 3,
                                                                             60.0, 7)
    lateral = make_cfg([])
    assert OmegaConf.to_container(lateral.steering) == {"_target_": "mbnav.nav.LateralSteering",
                                                        "alpha": 3.97}
    assert build_steering(make_cfg(["steering.alpha=0"])).alpha == 0.0       # the blind control
    with pytest.raises(ValueError, match=r"^steering\.alpha=1 is invalid: steering has no key "
                                         r"'alpha' \(keys: every, arc_deg, samples\)"):
        from mbnav.config.validation import validate
        validate(make_cfg(["readout=mbon_scan", "+steering.alpha=1"]))


@pytest.mark.parametrize("inputs", ["middle", (), (("middle",),), (("top", 0.0),),
                                    (("left", float("inf")),), (("left", True),)])
def test_readout_inputs_are_checked(inputs):
    class Odd(MBON):
        pass

    odd = Odd(10)
    odd.inputs = inputs
    with pytest.raises(ValueError, match=r"^readout\.inputs=.* is invalid: must be a non-empty "
                                         r"tuple of \(field, offset_deg\)"):
        readout_inputs(odd)


def test_readout_inputs_of_the_variants():
    assert readout_inputs(MBON(10)) is None                          # the middle fields
    assert readout_inputs(BilateralMBON(10)) == (("left", 0.0), ("right", 0.0))
    assert readout_inputs(OpponentMBON(10, turn_deg=30)) == (
        ("middle", 0.0), ("middle", 30.0), ("middle", -30.0))


@pytest.mark.parametrize("readout", ["mbon", "mbon_bilateral", "mbon_opponent", "mbon_scan"])
def test_mbon_on_perfect_memory_refused_at_start(readout, tmp_path):
    cfg = make_cfg(["encoder=perfect", f"readout={readout}", "cache_dir=null"])
    with pytest.raises(ValueError, match=r"^encoder='PerfectMemory' is invalid: must be a binary"):
        run(cfg, run_dir=tmp_path)
    assert not (tmp_path / "training.npz").exists()   # refused before the route was driven


def test_view_interval_must_be_a_multiple_of_the_control_period(tmp_path):
    cfg = make_cfg(["trial.snapshot_interval=0.15", "encoder.n_kc=100", "cache_dir=null"])
    with pytest.raises(ValueError, match=r"^trial\.snapshot_interval=0\.15 is invalid: must be "
                                         r"a positive multiple of (physics\.)?control_dt=0\.1$"):
        run(cfg, run_dir=tmp_path)


def test_capacity_stats_match_the_weights_and_formula():
    mb = MushroomBody(FlyHash(726, 2000, kappa=0.05, seed=3), MBON(2000))
    views = np.random.default_rng(2).integers(0, 256, (5, 726), dtype=np.uint8)
    mb.learn(views)
    s = capacity_stats(mb, n_queries=50)
    assert s["silenced_fraction"] == pytest.approx(float((mb.readout.weights == 0).float().mean()))
    assert s["false_familiar_theory"] == pytest.approx(theory.p_err(5, 2000, 0.05))
    assert 0.0 <= s["false_familiar"] <= 1.0


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    sim = Simulation(0)
    vision = Vision()
    training = train(sim, get_route("paper"), vision, cache_dir=tmp_path_factory.mktemp("c"))
    yield sim, vision, training
    sim.close()


def test_training_keeps_lateral_fields_and_renders_turned_views(setup):
    sim, vision, training = setup
    assert training.views_left.shape == training.views.shape == training.views_right.shape
    x, y, th = training.snapshot_poses[3]
    f = vision.fields(sim.render_at(x, y, th))
    np.testing.assert_array_equal(training.views_left[3], f["left"])
    turned = training.view_set("middle", 20.0, sim, vision)
    np.testing.assert_array_equal(
        turned[3], vision.fields(sim.render_at(x, y, th + np.radians(20.0)))["middle"])
    assert not np.array_equal(turned[3], training.views[3])


def test_teach_gives_each_memory_its_views(setup):
    sim, vision, training = setup
    enc = FlyHash(726, 1000, kappa=0.1, seed=0)
    opp = MushroomBody(enc, OpponentMBON(1000, turn_deg=25.0))
    teach(opp, training, sim, vision)
    n = len(training.views)
    assert opp.readout.attractive.n_learned == n and opp.readout.repulsive.n_learned == 2 * n
    bil = MushroomBody(enc, BilateralMBON(1000))
    teach(bil, training, sim, vision)
    ref = MBON(1000)
    ref.learn(enc(training.views_right))
    assert torch.equal(bil.readout.right.weights, ref.weights)


def test_scan_turns_toward_the_route_heading(setup):
    sim, vision, training = setup
    mb = MushroomBody(PerfectMemory(726), __import__("mbnav.models", fromlist=["x"]).StoredMemory())
    mb.learn(training.views)
    x, y, th = training.snapshot_poses[4]
    sim.reset(x, y, th + np.radians(20.0))
    best = ScanSteering(every=5, arc_deg=80.0, samples=9).best_offset(sim, mb, vision)
    assert best == pytest.approx(np.radians(-20.0))


def test_scanning_trial_counts_its_extra_renders(setup):
    sim, vision, training = setup
    mb = MushroomBody(FlyHash(726, 1000, kappa=0.1, seed=0), MBON(1000))
    scan = ScanSteering(every=4, samples=3)
    res = run_trial(sim, mb, training, vision=vision, v_test=0.16, steering=scan, duration=1.0,
                    noise=Noise())
    assert len(res.v) == 10 and res.extra_renders == 3 * 3   # scans at k = 0, 4, 8
    assert res.summary()["extra_renders"] == 9
    assert np.all(res.omega[:4] == res.omega[0]) and np.all(res.omega[4:8] == res.omega[4])
    again = run_trial(sim, mb, training, vision=vision, v_test=0.16, steering=scan,
                      duration=1.0, noise=Noise())             # reset: the count starts anew
    assert again.extra_renders == 9
    np.testing.assert_array_equal(again.omega, res.omega)


def test_graded_mbon_saturates_at_its_levels():
    rng = np.random.default_rng(4)
    views = codes(rng, 9, 100, 30)
    m = MBON(100, learning_rate=0.5, weight_bits=2)
    for v in views:                       # one view at a time: levels accumulate across calls
        m.learn(v[None])
    c = np.minimum(views.sum(0), 3)
    np.testing.assert_allclose(m.weights.numpy(), 0.5 ** c, rtol=1e-6)
    assert m.size_bits() == 200 and set(np.unique(m.weights.numpy())) <= {1.0, 0.5, 0.25, 0.125}
    with pytest.raises(ValueError, match=r"^weight_bits=0 is invalid"):
        MBON(10, 0.5, weight_bits=0)


def test_variant_labels_and_table(tmp_path):
    import pandas as pd

    from mbnav.analysis import readout_table, variant_label

    base = {"encoder.kappa": 0.05, "encoder.n_kc": 1000, "trial.snapshot_interval": 0.5,
            "steps": 10, "extra_renders": 0, "final_distance": 0.1, "success": True,
            "memory_bits": 1000, "n_views": 25}
    rows = [{**base, "readout": "MBON", "readout.learning_rate": 1.0},
            {**base, "readout": "MBON", "readout.learning_rate": 0.5, "readout.weight_bits": 2,
             "trial.snapshot_interval": 0.1, "memory_bits": 2000, "success": False},
            {**base, "readout": "MBON", "steering._target_": "mbnav.nav.ScanSteering",
             "steering.samples": 7, "steering.arc_deg": 60.0, "steering.every": 5,
             "extra_renders": 14},
            {**base, "readout": "StoredMemory", "steering._target_": "mbnav.nav.ScanSteering",
             "steering.samples": 3, "steering.arc_deg": 40.0, "steering.every": 2,
             "extra_renders": 15},
            # a table written before steering was a config group: the scanning MBON's columns
            {**base, "readout._target_": "mbnav.models.ScanningMBON", "readout.samples": 7,
             "readout.arc_deg": 60.0, "readout.every": 5, "steering.alpha": 3.97,
             "extra_renders": 14, "success": False}]
    df = pd.DataFrame(rows)
    assert [variant_label(r) for _, r in df.iterrows()] == [
        "MBON", "MBON η=0.5 2-bit Δ=0.1 s", "scan 7×60°/5", "memory scan 3×40°/2",
        "scan 7×60°/5"]
    t = readout_table(df).set_index("variant")
    assert t.loc["scan 7×60°/5", "extra_renders_per_period"] == pytest.approx(1.4)
    assert t.loc["scan 7×60°/5", "n"] == 2 and t.loc["scan 7×60°/5", "successes"] == 1
    assert t.loc["MBON η=0.5 2-bit Δ=0.1 s", "successes"] == 0
    assert t.loc["MBON", "memory_bits"] == 1000
