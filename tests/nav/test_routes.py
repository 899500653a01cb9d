"""The route registry (mbnav.nav.routes): every kind from one config node, its one-line errors,
random routes (reproducible, clear of obstacles, no self-crossing, both turn signs, in range),
and the sim layer importing no nav."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mbnav.nav import ROUTES
from mbnav.nav.planner import ROBOT_RADIUS, clearance_along
from mbnav.nav.pursuit import replay
from mbnav.nav.routes import (
    RANDOM,
    RANDOM_CLEARANCE,
    WAYPOINT_ROUTES,
    _crosses,
    check_random,
    length_range,
    occupancy,
    random_route,
    resolve_route,
    route_kind,
    route_label,
    route_names,
    trails,
)
from mbnav.sim import World, make_world


@pytest.fixture(scope="module")
def apartment():
    return make_world("apartment", 0)


def test_names_cover_every_kind_and_every_route_option():
    from mbnav.experiment import CONF_DIR

    kinds = {n: route_kind(n) for n in route_names()}
    assert {k for k in kinds.values()} == {"scripted", "planned", "trail", "random"}
    assert set(ROUTES) | set(WAYPOINT_ROUTES) | set(trails()) | {RANDOM} == set(kinds)
    assert {"tussock_east", "tussock_north"} == set(trails())
    assert route_kind("nowhere") is None
    for p in (Path(CONF_DIR) / "route").glob("*.yaml"):   # every option names a known route
        assert route_kind(p.stem) is not None, p


def test_every_kind_resolves(apartment):
    assert resolve_route("paper", None) is ROUTES["paper"]          # scripted: no world needed
    assert resolve_route({"name": "paper", "seed": None}, None) is ROUTES["paper"]
    planned = resolve_route("living_bedroom", apartment)
    assert planned.name == "living_bedroom" and planned.length() > 4
    assert planned.start[:2] == WAYPOINT_ROUTES["living_bedroom"][0]
    field = World("open", 0, (-10.0, 10.0, -10.0, 10.0), 3.0)    # a trail on an open field
    trail = resolve_route("tussock_east", field)
    assert trail.start[:2] == trails()["tussock_east"][0] and trail.length() > 8
    rnd = resolve_route({"name": RANDOM, "seed": 4, "length": [3, 4]}, apartment)
    assert rnd.name == RANDOM and 3 <= rnd.length() <= 4
    assert rnd.commands == random_route(apartment, 4, [3, 4]).commands
    wp = resolve_route("0.3,-1.3;0.3,0.5", apartment)             # waypoints, as --routes takes
    assert wp.name == "planned2" and route_label({"name": RANDOM, "seed": 4}) == "random4"


def test_build_route_of_a_config_is_the_registry_route():
    from mbnav.experiment import build_route, compose
    from mbnav.experiment.compose import world_options

    cfg = compose(["route=random", "route.seed=5", "route.length=4", "world=apartment"])
    world = make_world(cfg.world.name, cfg.world.seed, **world_options(cfg))
    route = build_route(cfg)
    assert route.commands == random_route(world, 5, 4).commands
    assert 4.0 - route.speed() * 0.1 <= route.length() <= 4.0    # whole control periods
    assert build_route(compose(["route=paper"])) is ROUTES["paper"]


@pytest.mark.parametrize("spec,match", [
    ("nowhere", r"^route=nowhere is invalid: must be a scripted route \(dining_sofa, "),
    ({"name": "nowhere"}, r"^route.name=nowhere is invalid: must be a scripted route "),
    ({"name": RANDOM}, r"^route.seed=None is invalid: must be an integer in \[0, 4294967295\]"),
    ({"name": RANDOM, "seed": -1}, r"^route.seed=-1 is invalid: must be an integer"),
    ({"name": RANDOM, "seed": True}, r"^route.seed=True is invalid: must be an integer"),
    ({"name": RANDOM, "seed": 1, "length": [50, 60]},
     r"^route.length=\[50, 60\] is invalid: must be a length in m .* within \[1.5, 12\] for "
     r"world.name=apartment"),
    ({"name": RANDOM, "seed": 1, "length": [5, 3]}, r"^route.length=\[5, 3\] is invalid: "),
    ({"name": RANDOM, "seed": 1, "length": "far"}, r"^route.length='far' is invalid: "),
    ({"name": RANDOM, "seed": 1, "length": 0}, r"^route.length=0 is invalid: "),
    ("1,2;x", r"^route=1,2;x is invalid: must be a route name or 'x,y;x,y;...' waypoints"),
])
def test_bad_specs_are_one_line_errors_naming_the_key(apartment, spec, match):
    with pytest.raises(ValueError, match=match) as err:
        resolve_route(spec, apartment)
    assert "\n" not in str(err.value)


def test_length_ranges_are_the_worlds():
    assert length_range("apartment") == ((3.0, 8.0), (1.5, 12.0))
    assert length_range("apartment_textured") == length_range("apartment")
    assert length_range("tussocks") == ((6.0, 20.0), (2.0, 40.0))
    assert check_random({"seed": 0, "length": None}, "tussocks") == (6.0, 20.0)
    assert check_random({"seed": 0, "length": 30}, "tussocks") == (30.0, 30.0)
    with pytest.raises(ValueError, match=r"^route.length=30 is invalid: .* within \[1.5, 12\]"):
        check_random({"seed": 0, "length": 30}, "apartment_textured")


def test_fast_occupancy_is_the_worlds_grid(apartment):
    for inflate in (0.0, 0.3, 0.38, 0.46):
        a, b = apartment.occupancy(0.05, inflate=inflate), occupancy(apartment, 0.05, inflate)
        assert np.array_equal(a[0], b[0]) and a[1:] == b[1:]


def test_crossing_polylines():
    assert _crosses(np.asarray([(0, 0), (2, 0), (2, 1), (1, -1)], float))
    assert not _crosses(np.asarray([(0, 0), (2, 0), (2, 1), (0, 1)], float))


def test_sim_imports_no_nav():
    code = ("import sys, mbnav.sim, mbnav.sim.tussocks; mbnav.sim.make_world('tussocks', 0); "
            "print(sorted(m for m in sys.modules if m.startswith(('mbnav.nav', 'torch'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.strip() == "[]"


# ------------------------------------------------------------------------- random routes (slow)
def _route_json(world: str, world_seed: int, seed: int) -> str:
    r = random_route(make_world(world, world_seed), seed)
    return json.dumps(r.to_dict())


@pytest.mark.slow
@pytest.mark.parametrize("world", ["apartment_textured", "tussocks"])
def test_random_route_is_the_same_in_another_process(world):
    here = str(Path(__file__).parent)
    code = (f"import sys; sys.path.insert(0, {here!r}); from test_routes import _route_json; "
            f"print(_route_json({world!r}, 3, 7))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=300).stdout.strip().splitlines()[-1]
    assert out == _route_json(world, 3, 7)
    assert _route_json(world, 3, 8) != out      # the waypoints come from route.seed alone


def _check_route(world, route, lo, hi):
    poses = replay(route.start, route.commands, step=0.01)
    gap = clearance_along(world, poses) - ROBOT_RADIUS
    assert gap.min() >= RANDOM_CLEARANCE, gap.min()
    assert not _crosses(poses[::2, :2])
    turned = np.asarray([w * d for _, w, d in route.commands])
    assert turned[turned > 0].sum() >= math.radians(15)
    assert -turned[turned < 0].sum() >= math.radians(15)
    assert lo - 1e-6 <= route.length() <= hi + 1e-6
    assert {c[0] for c in route.commands} == {route.speed()}


@pytest.mark.slow
@pytest.mark.parametrize("world,world_seed", [("apartment_textured", 0), ("apartment", 2),
                                              ("tussocks", 0), ("tussocks", 1)])
def test_random_routes_are_clear_simple_and_in_range(world, world_seed):
    w = make_world(world, world_seed)
    default, (_, top) = length_range(w)
    for seed in range(6):
        _check_route(w, random_route(w, seed), *default)
    short = round(default[0] + 1.0, 1)
    _check_route(w, random_route(w, 11, [short, short + 1]), short, short + 1)
    fixed = random_route(w, 12, short)
    assert short - fixed.speed() * 0.1 - 1e-9 <= fixed.length() <= short + 1e-9
    far = [int(top) + 10, int(top) + 20]
    with pytest.raises(ValueError, match=rf"^route.length=\[{far[0]}, {far[1]}\] is invalid: "
                                         rf"must be .* within \[.*, {top:g}\] for world"):
        random_route(w, 0, far)


@pytest.mark.slow
def test_random_route_is_driven_without_contact():
    """``train`` raises on any contact: the physics robot drives a random route at v_train."""
    from mbnav.nav import V_TRAIN, Vision, train
    from mbnav.sim import Simulation

    with Simulation(3) as sim:
        route = random_route(sim.world, 7).scaled(V_TRAIN)
        training = train(sim, route, Vision())
    assert len(training.views) >= 2
    assert clearance_along(sim.world, training.path[:, 1:3]).min() > ROBOT_RADIUS
