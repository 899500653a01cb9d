"""Route planning: A* and shortcutting (grid_search), pure pursuit (pursuit), the unicycle step
(geometry), and plan_route on real World geometry."""

import math

import numpy as np
import pytest

from mbnav.nav import geometry as GEO
from mbnav.nav import grid_search as G
from mbnav.nav import planner as P
from mbnav.nav import pursuit as U
from mbnav.sim.world import Box, World

RADIUS = P.ROBOT_RADIUS


def two_rooms() -> World:
    """4 × 4 m: a wall at x ≈ 2 with a 1.0 m doorway (y in [1.5, 2.5]); a table in the west room."""
    return World("two_rooms", 0, (0.0, 4.0, 0.0, 4.0), 2.4, obstacles=[
        Box("wall_s", 1.9, 2.1, 0.0, 1.5, 2.4), Box("wall_n", 1.9, 2.1, 2.5, 4.0, 2.4),
        Box("table", 0.3, 0.8, 2.6, 3.4, 0.7)])


# ------------------------------------------------------------------ grid algorithms
def test_astar_is_shortest_and_avoids_corners():
    g = np.zeros((5, 5), bool)
    g[1:4, 2] = True  # a vertical bar
    path = G.astar(g, (2, 0), (2, 4))
    assert path[0] == (2, 0) and path[-1] == (2, 4)
    assert all(not g[c] for c in path)
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(path, path[1:], strict=False)]
    assert all(max(abs(di), abs(dj)) == 1 for di, dj in steps)  # 8-connected moves
    cost = sum(math.sqrt(2) if di and dj else 1.0 for di, dj in steps)
    # it must cross column 2 at row 0 (or 4); (0, 2) can only be entered straight from (0, 1),
    # since a diagonal from (1, 1) would cut the bar's corner: (2,0)->(0,1) costs 1 + √2, then
    # 1 + 1 along row 0, then (0,3)->(2,4) 1 + √2.
    assert cost == pytest.approx(4 + 2 * math.sqrt(2))
    for a, (di, dj) in zip(path, steps, strict=False):
        if di and dj:  # no diagonal squeezes past a blocked orthogonal neighbour
            assert not g[a[0] + di, a[1]] and not g[a[0], a[1] + dj]


def test_astar_unreachable_returns_none():
    g = np.zeros((4, 4), bool)
    g[:, 2] = True
    assert G.astar(g, (0, 0), (0, 3)) is None
    assert G.astar(g, (0, 0), (0, 2)) is None  # goal blocked


def test_shortcut_keeps_endpoints_and_line_of_sight():
    g = np.zeros((20, 20), bool)
    g[5:15, 10] = True
    cells = G.astar(g, (10, 2), (10, 18))
    short = G.shortcut(g, cells)
    assert short[0] == cells[0] and short[-1] == cells[-1]
    assert len(short) < len(cells) and len(short) >= 3  # must bend around the wall
    assert all(G.segment_free(g, a, b) for a, b in zip(short, short[1:], strict=False))
    assert not G.segment_free(g, (10, 2), (10, 18))


def test_integrate_is_exact_on_a_circle():
    # ω = v / R for a quarter turn of length πR/2 ends at (R, R) from (0, 0) heading +x
    R, v = 0.5, 0.3
    x, y, th = 0.0, 0.0, 0.0
    n = 7
    for _ in range(n):
        x, y, th = GEO.integrate(x, y, th, v, v / R, (math.pi * R / 2) / v / n)
    assert (x, y, th) == pytest.approx((R, R, math.pi / 2), abs=1e-9)


def test_merge_sums_equal_consecutive_commands():
    cmds = [(0.3, 0.0, 0.1)] * 3 + [(0.3, 0.2, 0.1)] * 2 + [(0.3, 0.0, 0.1)]
    assert U.merge(cmds) == [(0.3, 0.0, 0.3), (0.3, 0.2, 0.2), (0.3, 0.0, 0.1)]


def test_pursue_follows_a_square_corner():
    poly = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    cmds = U.pursue(poly, (0.0, 0.0, 0.0), 0.3, 0.1, lookahead=0.4)
    end = U.replay((0.0, 0.0, 0.0), cmds)[-1]
    assert math.hypot(end[0] - 2.0, end[1] - 2.0) < 0.3 * 0.1  # within one control step
    assert all(v == 0.3 and abs(w) <= 0.3 * U.MAX_CURVATURE + 1e-9 for v, w, _ in cmds)


# ------------------------------------------------------------------ plan_route on a World
ROUTE_CASES = [
    [(0.6, 0.6), (3.4, 0.5)],  # through the doorway
    [(0.6, 0.6), (1.2, 2.2), (3.4, 3.4), (3.4, 0.5)],  # via waypoints, three sharp turns
    [(1.4, 3.6), (3.5, 2.0)],
]


@pytest.mark.parametrize("waypoints", ROUTE_CASES)
def test_plan_route_collision_free_and_ends_where_asked(waypoints):
    world, speed, dt = two_rooms(), 0.33, 0.1
    route = P.plan_route(world, waypoints, speed=speed, control_dt=dt)
    assert route.start[:2] == pytest.approx(waypoints[0])
    assert all(v == speed for v, _, _ in route.commands)
    for _, _, dur in route.commands:  # every command is a whole number of control periods
        assert dur / dt == pytest.approx(round(dur / dt), abs=1e-6) and dur > 0
    poses = U.replay(route.start, route.commands, step=0.01)
    assert all(world.is_free(x, y, RADIUS) for x, y, _ in poses)
    # End tolerance: the route stops at the control period closest to the goal, so the along-track
    # error is <= v·dt/2 (1.65 cm); pure pursuit's cross-track error at the end of the final
    # straight adds at most a few cm. 0.1 m is < 10 % of the smallest success radius used (1 m).
    end = poses[-1]
    assert math.hypot(end[0] - waypoints[-1][0], end[1] - waypoints[-1][1]) < 0.1
    # heading=None starts toward the first leg: the first command is straight or a gentle turn
    assert abs(route.commands[0][1]) < 0.5 * speed * U.MAX_CURVATURE


def test_plan_route_heading_is_respected():
    route = P.plan_route(two_rooms(), [(0.6, 0.6), (1.5, 0.6)], speed=0.2, heading=math.pi / 2)
    assert route.start == pytest.approx((0.6, 0.6, math.pi / 2))
    end = U.replay(route.start, route.commands)[-1]
    assert math.hypot(end[0] - 1.5, end[1] - 0.6) < 0.1


@pytest.mark.parametrize("waypoints, index, words", [
    ([(0.6, 0.6), (4.5, 1.0)], 1, "outside the world"),
    ([(-0.1, 0.6), (3.0, 1.0)], 0, "outside the world"),
    ([(0.6, 0.6), (2.0, 1.0)], 1, "inside furniture"),  # in the wall
    ([(0.6, 0.6), (0.55, 3.0)], 1, "inside furniture"),  # on the table
    ([(0.6, 0.6), (0.5, 3.7)], 1, "unreachable"),  # free, but in a pocket narrower than 2·0.38 m
    ([(0.6, 0.6), (1.0, 1.0), (1.0, 1.0)], 2, "must differ"),
])
def test_plan_route_bad_waypoints_name_index_and_value(waypoints, index, words):
    with pytest.raises(ValueError, match=rf"waypoints\[{index}\]=\(.*\) is invalid: .*{words}"):
        P.plan_route(two_rooms(), waypoints, speed=0.3)


def test_plan_route_unreachable_room():
    closed = World("closed", 0, (0.0, 4.0, 0.0, 4.0), 2.4,
                   obstacles=[Box("wall", 1.9, 2.1, 0.0, 4.0, 2.4)])
    with pytest.raises(ValueError, match=r"waypoints\[1\]=\(3, 2\) is invalid: unreachable from"):
        P.plan_route(closed, [(1.0, 2.0), (3.0, 2.0)], speed=0.3)


@pytest.mark.parametrize("kw, name", [({"speed": 0.0}, "speed"), ({"speed": -1}, "speed"),
                                      ({"speed": 0.3, "clearance": -0.1}, "clearance"),
                                      ({"speed": 0.3, "control_dt": 0}, "control_dt")])
def test_plan_route_bad_parameters(kw, name):
    with pytest.raises(ValueError, match=rf"^{name}=.* is invalid: must"):
        P.plan_route(two_rooms(), [(0.6, 0.6), (1.5, 0.6)], **kw)


def test_plan_route_passes_a_one_metre_doorway():
    """Inflation r + clearance = 0.38 m leaves a 0.24 m corridor through a 1.0 m doorway."""
    route = P.plan_route(two_rooms(), [(1.0, 2.0), (3.0, 2.0)], speed=0.3)
    poses = U.replay(route.start, route.commands)
    assert poses[:, 0].min() < 1.9 and poses[:, 0].max() > 2.1
    assert P.clearance_along(two_rooms(), poses).min() > RADIUS


# ------------------------------------------------------------------ the apartment
@pytest.mark.parametrize("seed", range(5))
def test_named_routes_plan_on_every_apartment_seed(seed):
    from mbnav.nav.routes import WAYPOINT_ROUTES  # the trails: tests/sim/test_tussocks.py
    from mbnav.sim.apartment import apartment

    world = apartment(seed)
    for name, wp in WAYPOINT_ROUTES.items():
        route = P.plan_route(world, wp, speed=0.4, name=name)
        poses = U.replay(route.start, route.commands, step=0.01)
        assert P.clearance_along(world, poses).min() > RADIUS, name
        assert math.hypot(*(poses[-1, :2] - np.asarray(wp[-1]))) < 0.1, name


def test_planned_route_is_collision_free_in_physics():
    """Driven by the PyBullet robot (train raises on any contact), the route ends near its goal.

    Physics adds wheel slip on turns; 0.15 m is still small next to the 1-2 m success radius.
    """
    from mbnav.nav import V_TRAIN, Vision, train
    from mbnav.nav.routes import WAYPOINT_ROUTES
    from mbnav.sim import Simulation

    wp = WAYPOINT_ROUTES["living_bedroom"]
    with Simulation(0) as sim:
        route = P.plan_route(sim.world, wp, speed=V_TRAIN, name="living_bedroom")
        training = train(sim, route, Vision())
        assert P.clearance_along(sim.world, training.path[:, 1:3]).min() > RADIUS
    assert math.hypot(training.end[0] - wp[-1][0], training.end[1] - wp[-1][1]) < 0.15


def test_doorway_is_passed_near_its_centre():
    """With the preferred 0.18 m extra margin the path threads a 1.0 m doorway within ±6 cm of its
    centre; a 0.85 m doorway is too narrow for that margin and is passed with `clearance` only."""
    for lo, hi in ((1.5, 2.5), (1.55, 2.4)):
        world = World("door", 0, (0.0, 4.0, 0.0, 4.0), 2.4, obstacles=[
            Box("wall_s", 1.9, 2.1, 0.0, lo, 2.4), Box("wall_n", 1.9, 2.1, hi, 4.0, 2.4)])
        route = P.plan_route(world, [(0.8, 0.8), (3.2, 3.3)], speed=0.3)
        poses = U.replay(route.start, route.commands, step=0.01)
        at_door = poses[np.argmin(np.abs(poses[:, 0] - 2.0))]
        assert lo < at_door[1] < hi
        if hi - lo >= 2 * (RADIUS + P.PREFERRED_CLEARANCE):
            assert abs(at_door[1] - (lo + hi) / 2) < 0.06
        assert P.clearance_along(world, poses).min() > RADIUS
