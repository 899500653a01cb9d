"""Closed-loop trials on the paper route with the real mbnav.models classes.

One simulation and one training run are shared by the module (``scope="module"``).
"""

import math

import numpy as np
import pytest
import torch

from mbnav.models import FlyHash, MushroomBody, PerfectMemory, StoredMemory
from mbnav.nav import (
    V_TEST,
    LateralSteering,
    Noise,
    Route,
    ScanSteering,
    Steering,
    Vision,
    get_route,
    run_trial,
    train,
)
from mbnav.nav.familiarity import plot_rotational_familiarity, rotational_familiarity
from mbnav.nav.route import PAPER_ALPHA
from mbnav.sim import Simulation

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    sim = Simulation(0)
    vision = Vision()
    training = train(sim, get_route("paper"), vision, cache_dir=tmp_path_factory.mktemp("cache"))
    yield sim, vision, training
    sim.close()


def perfect():
    return MushroomBody(PerfectMemory(726), StoredMemory())


def test_training_has_paper_shape(setup):
    sim, _, tr = setup
    assert tr.views.shape == (25, 726) and tr.views.dtype == np.uint8
    assert tr.snapshot_poses.shape == (25, 3)
    assert np.allclose(tr.path[::5, 0][:25], np.arange(25) * 0.5)
    assert tr.path[-1, 0] == pytest.approx(12.5)
    start, end = np.array(tr.start[:2]), np.array(tr.end)
    assert tuple(start) == pytest.approx((-1.0, -0.2)) and tr.start[2] == pytest.approx(0.0)
    assert np.linalg.norm(end - start) >= 3.0
    assert 4.2 < tr.length < 4.5


@pytest.mark.parametrize("world_seed", [0, 1, 2, 3, 4])
def test_driven_paper_route_ends_where_the_authors_did(world_seed):
    """Physics, not kinematics: the driven path ends within 0.15 m of world (0.72, -3.07) heading
    south within 10 degrees, without a collision (train raises on one), on every tuned world."""
    with Simulation(world_seed) as sim:
        tr = train(sim, get_route("paper"), Vision())
        x, y, th = tr.path[-1, 1:]
        assert math.hypot(x - 0.72, y + 3.07) < 0.15, (x, y)
        assert abs(math.degrees(th) + 90.0) < 10.0, th
        # the straight line from start to end is blocked by furniture
        line = np.linspace(tr.start[:2], tr.end, 200)
        hits = {n for p in line for n in sim.world.blocking(*p, sim.robot.base_radius)}
        assert "sofa" in hits, hits


def test_denser_views_span_the_same_stretch(setup):
    """The paper's last view is at 12.0 s: 25 views every 0.5 s, 121 every 0.1 s."""
    sim, vision, tr = setup
    dense = train(sim, get_route("paper"), vision, snapshot_interval=0.1)
    assert dense.views.shape == (121, 726)
    np.testing.assert_array_equal(dense.views[::5], tr.views)


def test_training_cache_roundtrip(setup, tmp_path):
    sim, vision, tr = setup
    a = train(sim, get_route("paper"), vision, cache_dir=tmp_path)
    files = list(tmp_path.glob("training_*.npz"))
    assert len(files) == 1
    b = train(sim, get_route("paper"), vision, cache_dir=tmp_path)  # from the file
    np.testing.assert_array_equal(a.views, b.views)
    np.testing.assert_array_equal(a.views, tr.views)


def test_colliding_or_leaving_route_is_an_error(setup):
    sim, vision, _ = setup
    into_wall = Route("bad", (-0.2, 0.9, math.pi / 2), [(0.4, 0.0, 3.0)])  # north into the counter
    with pytest.raises(ValueError, match="collides"):
        train(sim, into_wall, vision)
    with pytest.raises(ValueError, match="start pose"):
        train(sim, Route("bad", (-3.7, -1.0, 0.0), [(0.3, 0.0, 1.0)]), vision)


def test_perfect_memory_reaches_the_end(setup):
    sim, vision, tr = setup
    res = run_trial(sim, perfect(), tr, vision=vision, v_test=V_TEST, alpha=PAPER_ALPHA)
    s = res.summary()
    assert s["final_distance"] < 0.5, s
    assert s["success"] and s["coverage"] > 0.9
    assert s["steps"] == len(res.arrays()["omega"]) == round(tr.length / V_TEST / 0.1)


def test_blind_controller_fails(setup):
    sim, vision, tr = setup
    s = run_trial(sim, perfect(), tr, vision=vision, v_test=V_TEST, alpha=0.0).summary()
    assert not s["success"] and s["final_distance"] > 2.3, s


@pytest.mark.parametrize("offset_deg", [15.0, -15.0])
def test_steering_turns_back_toward_route(setup, offset_deg):
    sim, vision, tr = setup
    x, y, th = tr.snapshot_poses[3]  # on the straight western leg
    short = Route("probe", (x, y, th + math.radians(offset_deg)), [(0.1, 0.0, 1.0)])
    probe = type(tr)(short, tr.views, tr.snapshot_poses, tr.path)
    probe.path = tr.path.copy()
    probe.path[0, 1:4] = short.start  # run_trial starts at path[0]
    res = run_trial(sim, perfect(), probe, vision=vision, v_test=V_TEST, alpha=1.0, duration=0.5)
    first = res.arrays()["omega"][:3]
    assert np.all(np.sign(first) == -np.sign(offset_deg)), first


def test_same_seed_same_trajectory(setup):
    sim, vision, tr = setup
    noise = Noise(motor=0.05, image=2.0, start_pose=0.05, start_heading=0.03)
    kw = dict(vision=vision, v_test=V_TEST, alpha=1.0, duration=4.0, noise=noise)
    a = run_trial(sim, perfect(), tr, rng=np.random.default_rng(7), **kw).arrays()
    b = run_trial(sim, perfect(), tr, rng=np.random.default_rng(7), **kw).arrays()
    c = run_trial(sim, perfect(), tr, rng=np.random.default_rng(8), **kw).arrays()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert not np.array_equal(a["x"], c["x"])


def test_flyhash_trial_and_rotational_familiarity(setup, tmp_path):
    sim, vision, tr = setup
    model = MushroomBody(FlyHash(726, 1000, kappa=0.1, seed=0), StoredMemory())
    s = run_trial(sim, model, tr, vision=vision, v_test=V_TEST, alpha=1.0, duration=2.0).summary()
    assert s["steps"] == 20 and np.isfinite(s["final_distance"])
    offs = np.arange(-30, 31, 15)
    r = rotational_familiarity(perfect(), sim, tr, tr.snapshot_poses[1:6], offs, vision)
    assert r["novelty"].shape == (5, 5)
    mid = list(offs).index(0)
    assert np.all(r["novelty"][:, mid] <= r["novelty"].min(axis=1) + 1e-6)  # minimum on the route
    assert np.mean(r["signal"][:, -1]) > 0 > np.mean(r["signal"][:, 0])
    plot_rotational_familiarity(r, tmp_path / "rf.png")
    assert (tmp_path / "rf.png").stat().st_size > 1000


def test_a_policy_object_is_the_alpha_shorthand(setup):
    """``steering=LateralSteering(a)`` and ``alpha=a`` are the same trial, array for array."""
    sim, vision, tr = setup
    noise = Noise(motor=0.05, image=2.0, start_pose=0.05, start_heading=0.03)
    kw = dict(vision=vision, v_test=V_TEST, duration=2.0, noise=noise)
    a = run_trial(sim, perfect(), tr, alpha=1.5, rng=np.random.default_rng(3), **kw)
    b = run_trial(sim, perfect(), tr, steering=LateralSteering(alpha=1.5),
                  rng=np.random.default_rng(3), **kw)
    for k, v in a.arrays().items():
        np.testing.assert_array_equal(v, b.arrays()[k], err_msg=k)
    assert a.extra_renders == b.extra_renders == 0 and np.std(a.omega) > 0


class Recorder:
    """A steering policy of one's own: a constant turn, recording what the loop hands it."""

    def __init__(self, w):
        self.w, self.calls, self.extra_renders = w, [], 0

    def reset(self):
        self.calls = []

    def omega(self, k, d_left, d_right, sim, model, vision):
        self.calls.append((k, d_left, d_right))
        return self.w


def test_the_loop_asks_the_policy_each_period(setup):
    sim, vision, tr = setup
    rec = Recorder(0.3)
    assert isinstance(rec, Steering)
    res = run_trial(sim, perfect(), tr, vision=vision, v_test=V_TEST, steering=rec,
                    duration=1.0)
    assert [c[0] for c in rec.calls] == list(range(10))
    np.testing.assert_array_equal(res.omega, np.full(10, 0.3))          # no motor noise
    np.testing.assert_array_equal(res.d_left, [c[1] for c in rec.calls])
    assert res.theta[-1] > res.theta[0] + 0.2                           # it turned left


@pytest.mark.parametrize("kw, match", [
    ({}, r"^steering=None is invalid: must be a steering policy"),
    ({"alpha": 1.0, "steering": LateralSteering(1.0)}, r"^steering=LateralSteering\(alpha=1\.0\) "
                                                       r"is invalid: .*not both \(alpha=1\.0\)"),
    ({"steering": 3.97}, r"^steering='float' is invalid: must be a steering policy with reset"),
    ({"alpha": -1.0}, r"^alpha=-1\.0 is invalid: must be a finite number in \[0"),
])
def test_bad_steering_is_refused(setup, kw, match):
    sim, vision, tr = setup
    with pytest.raises(ValueError, match=match):
        run_trial(sim, perfect(), tr, vision=vision, v_test=V_TEST, duration=0.5, **kw)


@pytest.mark.parametrize("make, match", [
    (lambda: ScanSteering(arc_deg=0.0), r"^arc_deg=0\.0 is invalid"),
    (lambda: ScanSteering(arc_deg=180.0), r"^arc_deg=180\.0 is invalid"),
    (lambda: ScanSteering(samples=0), r"^samples=0 is invalid"),
    (lambda: ScanSteering(samples=65), r"^samples=65 is invalid: must be an integer in \[1, 64\]"),
    (lambda: ScanSteering(every=0), r"^every=0 is invalid"),
    (lambda: ScanSteering(every=2.5), r"^every=2\.5 is invalid"),
    (lambda: LateralSteering(alpha=float("nan")), r"^alpha=nan is invalid"),
])
def test_policy_bad_settings(make, match):
    with pytest.raises(ValueError, match=match):
        make()
