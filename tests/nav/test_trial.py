"""Closed-loop trials on the paper route with the real mbnav.models classes.

One simulation and one training run are shared by the module (``scope="module"``).
"""

import math

import numpy as np
import pytest
import torch

from mbnav.models import FlyHash, MushroomBody, PerfectMemory, StoredMemory
from mbnav.nav import V_TEST, Noise, Route, Vision, get_route, run_trial, train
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
