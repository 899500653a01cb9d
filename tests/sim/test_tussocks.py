"""The outdoor tussock world (mbnav.sim.tussocks, world=tussocks): layout by seed, bad options,
collisions named by clump, the trails' routes planned and driven collision-free, blocked routes
refused with the blocker named, and a skyline at every heading."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbnav.nav.planner import plan_route
from mbnav.nav.pursuit import replay
from mbnav.nav.route import V_TRAIN
from mbnav.sim import Simulation, make_world
from mbnav.sim.tussocks import (
    BUSH_HEIGHT,
    BUSH_WIDTH,
    FLOOR_MARGIN,
    HALF,
    LANDMARK_SPACING,
    LOOKS,
    N_LANDMARKS,
    SKYLINE_RADIUS,
    TRAILS,
    TUSSOCK_HEIGHT,
    TUSSOCK_WIDTH,
    tussocks,
)

ROBOT = 0.28


@pytest.fixture(scope="module")
def sim():
    with Simulation(0, world="tussocks") as s:  # the atlas comes from the (checked) cache
        yield s


@pytest.fixture(scope="module")
def routes():
    w = make_world("tussocks", 0)
    return {name: plan_route(w, TRAILS[name], speed=V_TRAIN, name=name)
            for name in TRAILS}


def test_layout_is_deterministic_by_seed_and_within_its_ranges():
    a, b, c = tussocks(3), tussocks(3), tussocks(4)
    assert a.to_dict() == b.to_dict()
    assert a.to_dict()["obstacles"] != c.to_dict()["obstacles"]
    assert a.name == "tussocks" and a.ceiling_rgb is None and a.texture is not None
    assert a.bounds == (-HALF, HALF, -HALF, HALF)
    clumps = {o.name for o in a.obstacles}
    assert len(clumps) >= 200 and all(n.startswith(("tussock_", "bush_")) for n in clumps)
    for o in a.obstacles:
        wide, tall = (BUSH_WIDTH, BUSH_HEIGHT) if o.name.startswith("bush_") else (
            TUSSOCK_WIDTH, TUSSOCK_HEIGHT)
        assert 0.5 * wide[0] - 1e-9 <= o.xmax - o.xmin <= wide[1] + 1e-9, o  # lobes: 0.5-0.8 w
        assert 0.5 * tall[0] - 1e-9 <= o.zmax <= tall[1] + 1e-9, o
        assert max(np.abs(o.center[:2])) < HALF
    bushes = [o for o in a.obstacles if o.name.startswith("bush_")]
    assert sum(o.zmax > 0.6 for o in bushes) > 20  # above the camera (0.6 m): a broken horizon
    panels = [d for d in a.decor if d.name.startswith("skyline_")]
    assert len(panels) == 12 == len(a.decor) and all(d.material == "treeline" for d in panels)
    assert a.floor_material == "grass"


@pytest.mark.parametrize("key,value,text", [
    ("density", -0.5, "density=-0.5 is invalid: must be a number in [0, 5]"),
    ("n_tussocks", 0, "n_tussocks=0 is invalid: must be an integer in [1, 2000]"),
    ("skyline_radius", 8.0, "skyline_radius=8.0 is invalid: must be in (10.5, 14] m"),
])
def test_bad_options_name_the_key_value_and_range(key, value, text):
    with pytest.raises(ValueError) as err:
        make_world("tussocks", 0, **{key: value})
    assert str(err.value).startswith(text) and "\n" not in str(err.value)


@pytest.mark.parametrize("key,value,text", [
    ("version", 3, "version=3 is invalid: must be one of 1, 2"),
    ("version", True, "version=True is invalid: must be one of 1, 2"),
    ("n_landmarks", -1, "n_landmarks=-1 is invalid: must be an integer in [0, 40]"),
    ("n_landmarks", 41, "n_landmarks=41 is invalid: must be an integer in [0, 40]"),
    ("n_landmarks", 2.5, "n_landmarks=2.5 is invalid: must be an integer in [0, 40]"),
])
def test_bad_looks_name_the_argument_value_and_range(key, value, text):
    with pytest.raises(ValueError) as err:
        tussocks(0, **{key: value})
    assert str(err.value).startswith(text) and "\n" not in str(err.value)


def test_landmark_trees_stand_between_the_floor_and_the_skyline():
    for seed in range(5):
        w = tussocks(seed, version=2)
        crowns = [d for d in w.decor if d.name.startswith("landmark_")
                  and not d.name.endswith("_trunk")]
        trunks = [d for d in w.decor if d.name.endswith("_trunk")]
        assert 5 <= len(crowns) <= N_LANDMARKS and len(trunks) == len(crowns), seed
        for c in crowns:
            x, y, _ = c.center
            assert c.zmax > 0.6 + 4.0 and c.material == "bush"   # well above the camera
            for cx, cy in ((c.xmin, c.ymin), (c.xmax, c.ymax)):  # every corner in the ring
                assert HALF + FLOOR_MARGIN < max(abs(cx), abs(cy)) < SKYLINE_RADIUS, (seed, c)
            assert all(math.hypot(x - o.center[0], y - o.center[1]) >= LANDMARK_SPACING
                       for o in crowns if o is not c)
    assert not [d for d in tussocks(0, version=2, skyline_radius=11.0).decor
                if "landmark" in d.name]
    assert len(tussocks(0, version=2, n_landmarks=0).decor) == 12


def test_version_2_draws_the_same_clutter_with_other_looks():
    old, new = tussocks(2), tussocks(2, version=2)
    assert tussocks(2, version=1).to_dict() == old.to_dict()  # version 1 is the default
    assert old.floor_material == "grass" and len(old.decor) == 12
    assert new.floor_material == "meadow" and any("landmark" in d.name for d in new.decor)
    assert sum(d.material == "groves" for d in new.decor) == 12
    assert all(d.material == "treeline" and d.zmax <= LOOKS[1]["skyline"][0][1]
               for d in old.decor)
    geometry = [[(o.name, o.xmin, o.xmax, o.ymin, o.ymax, o.zmin, o.zmax) for o in w.obstacles]
                for w in (old, new)]
    assert geometry[0] == geometry[1]  # so a random route (route.seed) is the same route
    grey = [[o.rgb[1] for o in w.obstacles if o.name.startswith("tussock_")]
            for w in (old, new)]
    assert 0.12 <= min(grey[0]) and max(grey[0]) <= 0.35
    assert max(grey[1]) > 0.45 and min(grey[1]) < 0.2  # dark to pale straw


def test_groves_vary_the_skyline_at_the_scale_the_blur_keeps():
    """The silhouette's height, averaged over 4 m (about the 7x7 blur's 19 degrees at 13-25 m),
    varies at least twice as much on the groves' panels as on the first field's treeline."""
    from mbnav.sim.textures import groves, treeline

    def spread(pattern, height, seed):
        t = 0.04
        h, w = int(round((height + 1.0) / t)), 700
        p = pattern(h, w, np.random.default_rng(seed), t)
        top = (p < p.max() - 1e-6).sum(axis=0) * t  # m of tree or hill above the panel's foot
        k = int(4.0 / t)
        return np.convolve(top, np.ones(k) / k, "valid").std()

    old = [spread(treeline, np.mean(LOOKS[1]["skyline"][0]), s) for s in range(4)]
    new = [spread(groves, np.mean(LOOKS[2]["skyline"][0]), s) for s in range(4)]
    assert np.mean(new) > 2.0 * np.mean(old), (old, new)


def test_knobs_change_the_clutter():
    few, many = tussocks(0, n_tussocks=50, density=0.0), tussocks(0, n_tussocks=400)
    assert len({o.name for o in few.obstacles}) == 50
    assert len(many.obstacles) > len(tussocks(0).obstacles)


def test_a_collision_with_a_tussock_is_reported_by_its_name(sim):
    w = sim.world
    # an isolated clump, approached from the west along a free line
    for o in w.obstacles:
        x, y = o.xmin - ROBOT - 0.3, (o.ymin + o.ymax) / 2
        others = [b for b in w.obstacles if b.name != o.name and b.distance(x + 0.3, y) < 1.2]
        if not others and w.is_free(x, y, ROBOT + 0.05) and abs(x) < HALF - 1:
            break
    sim.reset(x, y, 0.0)
    hits = []
    for _ in range(40):
        hits += sim.step(0.3, 0.0)
    assert hits and hits[0] == o.name, (hits, o.name)


def test_trail_routes_are_planned_through_gaps_and_every_seed_keeps_them_clear(routes):
    for name, route in routes.items():
        assert 8.0 <= route.length() <= 15.0, name
        poses = replay(route.start, route.commands)
        turns = np.diff(np.asarray(TRAILS[name]), axis=0)
        assert 2 <= len(turns) - 1 <= 4
        for seed in range(5):  # the same commands stay collision-free on every world seed
            w = tussocks(seed)
            assert all(w.is_free(float(x), float(y), ROBOT + 0.1) for x, y, _ in poses[::5])
            near = [o for o in w.obstacles if any(o.distance(float(x), float(y)) < 2.0
                                                  for x, y, _ in poses[::25])]
            assert len(near) >= 15  # clutter lines the trail (clump centres 1.86 m out or more)


def test_training_drive_is_collision_free_with_physics(sim, routes):
    for name, route in routes.items():
        sim.reset(*route.start)
        hits = []
        for v, w, dur in route.commands:
            for _ in range(int(round(dur / sim.control_dt))):
                hits += sim.step(v, w)
        x, y, _ = sim.pose()
        end = TRAILS[name][-1]
        assert not hits, (name, hits)
        assert math.hypot(x - end[0], y - end[1]) < 0.3, name


def test_blocked_routes_are_refused_naming_the_blocker():
    w = tussocks(0)
    o = next(b for b in w.obstacles if abs(b.center[0]) < 8 and abs(b.center[1]) < 8)
    with pytest.raises(ValueError, match=rf"waypoints\[1\].*inside.*{o.name}"):
        plan_route(w, [TRAILS["tussock_east"][0], o.center[:2]], speed=V_TRAIN)
    dense = tussocks(0, n_tussocks=800)  # the trails' gaps are no longer joined
    with pytest.raises(ValueError, match=r"unreachable.*blocked by (tussock|bush)_\d+"):
        plan_route(dense, [(-4.0, -4.0), (-6.0, 2.0)], speed=V_TRAIN, resolution=0.1)


def test_skyline_and_sky_at_every_heading(sim):
    for x, y in [TRAILS[t][k] for t in TRAILS for k in (0, 2, -1)]:
        for k in range(8):
            img = sim.render_at(x, y, k * math.pi / 4).astype(float).mean(axis=2)
            sky, trees, ground = img[:4].mean(), img[14:23].mean(), img[30:].mean()
            assert (img[:3] > 200).mean() > 0.25, (x, y, k)     # open sky, no ceiling
            assert sky - trees > 40, (x, y, k, sky, trees)      # a dark skyline below it
            assert abs(ground - sky) > 40, (x, y, k, ground)
            assert img[:24].std(axis=1).max() > 10               # an uneven outline



@pytest.mark.parametrize("overrides,message", [
    (["world=tussocks"], None),
    (["world=tussocks", "route=tussock_north", "world.n_tussocks=400", "world.density=0"], None),
    (["world=tussocks", "world.density=-1"],
     "world.density=-1.0 is invalid: must be a finite number in [0, 5]"),
    (["world=tussocks", "world.n_tussocks=0"],
     "world.n_tussocks=0 is invalid: must be an integer in [1, 2000]"),
    (["world=tussocks", "world.skyline_radius=9"],
     "world.skyline_radius=9.0 is invalid: must be a finite number in (10.5, 14]"),
    (["world=apartment", "world.n_tussocks=100"],
     "world.n_tussocks=100 is invalid: must be null for world.name=apartment, which does not "
     "take it (world=tussocks does;"),
])
def test_config_keys_are_fenced_and_belong_to_the_tussock_world(overrides, message):
    from hydra import compose, initialize_config_dir

    from mbnav import config as mbconfig
    from mbnav.experiment import CONF_DIR, world_options

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    if message is None:
        mbconfig.validate(cfg)
        w = make_world(cfg.world.name, cfg.world.seed, **world_options(cfg))
        assert w.name == "tussocks"
        return
    with pytest.raises(ValueError) as err:
        mbconfig.validate(cfg)
    assert str(err.value).startswith(message), str(err.value)
