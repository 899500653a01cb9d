"""The route registry: every route the package drives, resolved in one place.

A route is named by ``route.name`` (conf/route/<name>.yaml) and is one of four kinds:

* **scripted**: a fixed start and (v, ω, duration) commands, :data:`mbnav.nav.route.ROUTES`
  (``paper``, ``kitchen_bedroom``, ``living``, ``dining_sofa``); the same on every world;
* **planned**: named waypoints of the apartment, :data:`WAYPOINT_ROUTES` (``living_bedroom``,
  ``bedroom_out``), planned on the chosen world and seed by :func:`mbnav.nav.planner.plan_route`;
* **trail**: a world's own trails (:data:`mbnav.sim.tussocks.TRAILS`: ``tussock_east``,
  ``tussock_north``), waypoints that the world keeps free of clutter, planned the same way;
* **random**: ``route=random`` draws a route from ``route.seed`` in the chosen world
  (:func:`random_route`), ``route.length`` metres long.

:func:`resolve_route` turns a config node (``cfg.route``), a name, a Route or waypoints
(``"x,y;x,y;..."`` or a list of (x, y), as ``python -m mbnav.fitness --routes`` takes them) into a
:class:`mbnav.nav.route.Route`; :func:`route_names` lists the names and :func:`check_route_name`
refuses another in one line. Planned, trail and random routes are planned at the paper's
v_train (:data:`mbnav.nav.route.V_TRAIN`); the run scales them to ``trial.v_train`` afterwards
(:meth:`Route.scaled` keeps the path), so a route's path never depends on the speed.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping

import numpy as np

from mbnav.config import fail
from mbnav.nav.planner import ROBOT_RADIUS, clearance_along, plan_route
from mbnav.nav.pursuit import replay
from mbnav.nav.route import ROUTES, V_TRAIN, Route

# Named waypoint routes for the apartment, planned per world by ``plan_route`` (numbers measured
# at 0.397 m/s on world seed 0 before the dining table moved). Each ends > 3 m from its start and
# from where a blind robot (ω = 0) stops, so that neither staying put nor driving blind passes
# a 2 m radius.
# * living_bedroom: from the living room's south-east (0.3, -1.3)
#   north past the dining table, west under the counter, through the bedroom doorway (x = -2.08,
#   y 0.45-1.45), then south into the bedroom; 5.8 m, 14.5 s, 30 views, turns of r >= 0.9 m.
#   Blind: north into the kitchen gap, ~4 m from the end.
# * bedroom_out: north out of the bedroom, east through its doorway, then south-east across the
#   living room to (0.4, -1.3); 5.4 m, 13.6 s. Blind: stops at the bedroom's north wall, ~4 m
#   from the end. (Its first 2 m follow the scripted paper route's, reversed direction aside.)
WAYPOINT_ROUTES: dict[str, list[tuple[float, float]]] = {
    "living_bedroom": [(0.3, -1.3), (0.3, 0.5), (-2.5, 0.95), (-2.9, -0.5)],
    "bedroom_out": [(-3.0, -0.3), (-2.9, 0.95), (-1.3, 0.9), (0.4, -1.3)],
}
RANDOM = "random"
#: Clearance (m) a random route keeps between the robot's footprint and every obstacle.
RANDOM_CLEARANCE = 0.10
#: Largest heading change (degrees) of a random route in one direction: no loops.
MAX_TURN_DEG = 150.0
#: Deterministic attempts (route seed, attempt) before a length range counts as out of reach.
RANDOM_ATTEMPTS = 300
#: Default length range (m) of a random route and the longest range each world can hold.
APARTMENT_LENGTH, APARTMENT_LENGTH_LIMIT = (3.0, 8.0), (1.5, 12.0)


def trails() -> dict[str, tuple[tuple[float, float], ...]]:
    """The worlds' own trails: name -> waypoints (mbnav.sim.tussocks.TRAILS)."""
    from mbnav.sim.tussocks import TRAILS

    return dict(TRAILS)


def route_kind(name) -> str | None:
    """``"scripted"``, ``"planned"``, ``"trail"``, ``"random"``, or None for an unknown name."""
    if name in ROUTES:
        return "scripted"
    if name in WAYPOINT_ROUTES:
        return "planned"
    if name in trails():
        return "trail"
    return "random" if name == RANDOM else None


def route_names() -> list[str]:
    """Every route name, sorted: scripted, planned, trails and ``random``."""
    return sorted({*ROUTES, *WAYPOINT_ROUTES, *trails(), RANDOM})


def allowed_names() -> str:
    """The route names as the one-line errors list them, by kind."""
    return (f"a scripted route ({', '.join(sorted(ROUTES))}), a planned one "
            f"({', '.join(sorted(WAYPOINT_ROUTES))}), a world's trail "
            f"({', '.join(sorted(trails()))}) or {RANDOM} (route.seed, route.length)")


def check_route_name(name, key: str = "route.name") -> None:
    """Refuse an unknown route name in one line naming ``key``."""
    if route_kind(name) is None:
        raise fail(key, name, allowed_names(), as_typed=True)


def route_label(spec) -> str:
    """Short name of a route spec for tables and file names."""
    if isinstance(spec, Mapping) or hasattr(spec, "name"):
        name = spec["name"] if isinstance(spec, Mapping) else spec.name
        seed = spec.get("seed") if isinstance(spec, Mapping) else None
        return f"{name}{seed}" if name == RANDOM and seed is not None else str(name)
    if isinstance(spec, str) and ";" not in spec:
        return spec
    pts = spec if not isinstance(spec, str) else spec.split(";")
    return f"planned{len(pts)}"


def resolve_route(spec, world, speed: float | None = None, key: str = "route") -> Route:
    """The Route of ``spec`` on ``world`` (a :class:`mbnav.sim.World`).

    ``spec``: a config node or mapping with ``name`` (and, for ``random``, ``seed`` and
    ``length``), a route name, a Route (returned as it is), or waypoints ``"x,y;x,y;..."`` / a
    list of (x, y) planned on ``world``. Planned, trail, waypoint and random routes are planned
    at ``speed`` (default the paper's v_train). ``key`` prefixes the config keys in the one-line
    errors (``route.name``, ``route.seed``, ``route.length``)."""
    v = V_TRAIN if speed is None else speed
    if isinstance(spec, Route):
        return spec
    if isinstance(spec, Mapping) or (hasattr(spec, "get") and hasattr(spec, "keys")):
        name = spec.get("name")
        check_route_name(name, f"{key}.name")
        if name == RANDOM:
            return random_route(world, spec.get("seed"), spec.get("length"), speed=v, key=key)
        return resolve_route(name, world, speed, key)
    if isinstance(spec, str) and ";" not in spec:
        kind = route_kind(spec)
        if kind is None:
            raise fail(f"{key}.name" if key != "route" else key, spec,
                       f"{allowed_names()}, or waypoints 'x,y;x,y;...'", as_typed=True)
        if kind == "scripted":
            return ROUTES[spec]
        if kind == RANDOM:
            raise fail(f"{key}.seed", None, "an integer in [0, 4294967295]: route=random "
                       "draws its route from route.seed")
        waypoints = WAYPOINT_ROUTES[spec] if kind == "planned" else trails()[spec]
        return plan_route(world, waypoints, speed=v, name=spec)
    pts = spec
    if isinstance(spec, str):
        try:
            pts = [tuple(float(c) for c in p.split(",")) for p in spec.split(";") if p.strip()]
        except ValueError:
            raise fail(key, spec, "a route name or 'x,y;x,y;...' waypoints",
                       as_typed=True) from None
    return plan_route(world, pts, speed=v, name=route_label(spec))


# --------------------------------------------------------------------------- random routes
def length_range(world) -> tuple[tuple[float, float], tuple[float, float]]:
    """(default, limit) length ranges (m) of a random route in ``world`` (a World or its name):
    3-8 m (at most 1.5-12 m) in the apartments, the world's own ROUTE_LENGTH (6-20 m, at most
    2-40 m) in the tussock field; other worlds: the apartment's ranges."""
    if getattr(world, "name", world) == "tussocks":
        from mbnav.sim.tussocks import ROUTE_LENGTH, ROUTE_LENGTH_LIMIT

        return ROUTE_LENGTH, ROUTE_LENGTH_LIMIT
    return APARTMENT_LENGTH, APARTMENT_LENGTH_LIMIT


def check_random(node, world, key: str = "route") -> tuple[float, float]:
    """Refuse, in one line, a ``route=random`` node's ``seed`` (an integer) or ``length`` that
    ``world`` (a World or its name) cannot hold, without planning; returns the length range."""
    seed = node.get("seed")
    if not (isinstance(seed, int | np.integer) and not isinstance(seed, bool)
            and 0 <= seed <= 2**32 - 1):
        raise fail(f"{key}.seed", seed, "an integer in [0, 4294967295]: route=random draws "
                   "its route from route.seed")
    return _length_bounds(getattr(world, "name", world), node.get("length"), key)


def _length_bounds(world_name: str, length, key: str) -> tuple[float, float]:
    default, (lo_lim, hi_lim) = length_range(world_name)
    allowed = (f"a length in m (a number, or a [min, max] range with min <= max) within "
               f"[{lo_lim:g}, {hi_lim:g}] for world.name={world_name}, or null for "
               f"{default[0]:g}-{default[1]:g} m")
    if length is None:
        return default
    number = isinstance(length, int | float) and not isinstance(length, bool)
    value = length if number or isinstance(length, str) else list(length)
    nums = [value, value] if number else value
    ok = isinstance(nums, list) and len(nums) == 2 and all(
        isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in nums)
    if not ok or not lo_lim <= nums[0] <= nums[1] <= hi_lim:
        raise fail(f"{key}.length", value, allowed)
    return float(nums[0]), float(nums[1])


def _crosses(path: np.ndarray) -> bool:
    """True if the polyline ``path`` (N, 2) crosses itself (segments two or more apart)."""
    a, b = path[:-1], path[1:]
    n = len(a)
    if n < 3:
        return False

    def orient(p, q, r):  # sign of (q - p) x (r - p), broadcast
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    i, j = np.triu_indices(n, k=2)
    p1, q1, p2, q2 = a[i], b[i], a[j], b[j]
    hit = ((orient(p1, q1, p2) * orient(p1, q1, q2) < 0)
           & (orient(p2, q2, p1) * orient(p2, q2, q1) < 0))
    return bool(hit.any())


def _waypoints(rng, world, target: float, margin: float):
    """Random waypoints (rounded to 1 cm): a free start, then legs of 0.2-0.37 x ``target``
    (at least 0.6 m, at most 30 % of the world's diagonal) turning 20-90° either way, each
    straight leg ``margin`` m clear of every obstacle and crossing none before it (a dead end
    steps back one waypoint), until the polyline is 1.2 x ``target`` long; None after 200
    draws."""
    xmin, xmax, ymin, ymax = world.bounds
    diag = math.hypot(xmax - xmin, ymax - ymin)
    boxes = np.asarray([(b.xmin, b.xmax, b.ymin, b.ymax) for b in world.obstacles],
                       float).reshape(-1, 4)

    def clear(a, b) -> bool:   # clearance_along of points every 5 cm, all boxes at once
        n = max(2, int(math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / 0.05)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        p = np.asarray(a)[None] + t * (np.asarray(b) - np.asarray(a))[None]
        x, y = p[:, :1], p[:, 1:]
        walls = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y]).min()
        dx = np.maximum(np.maximum(boxes[:, 0] - x, 0.0), x - boxes[:, 1])
        dy = np.maximum(np.maximum(boxes[:, 2] - y, 0.0), y - boxes[:, 3])
        return bool(min(walls, np.hypot(dx, dy).min(initial=np.inf)) >= margin)

    for _ in range(200):
        p = (round(float(rng.uniform(xmin, xmax)), 2), round(float(rng.uniform(ymin, ymax)), 2))
        if clear(p, p):
            break
    else:
        return None
    pts, headings, tries = [p], [float(rng.uniform(-math.pi, math.pi))], 0
    while _polyline(pts) < 1.2 * target and len(pts) <= 16 and tries < 200:
        tries += 1
        turn = 0.0 if len(pts) == 1 else math.copysign(math.radians(float(rng.uniform(
            20.0, 90.0))), rng.random() - 0.5)
        h = headings[-1] + turn
        leg = min(max(target / 3.5 * float(rng.uniform(0.7, 1.3)), 0.6), 0.3 * diag)
        q = (round(pts[-1][0] + leg * math.cos(h), 2), round(pts[-1][1] + leg * math.sin(h), 2))
        if clear(pts[-1], q) and not _crosses(np.asarray([*pts, q])):
            pts.append(q)
            headings.append(h)
        elif tries % 10 == 0 and len(pts) > 1:     # a dead end: step back one waypoint
            pts.pop()
            headings.pop()
        elif len(pts) == 1:
            headings[0] = float(rng.uniform(-math.pi, math.pi))
    return pts if _polyline(pts) >= target else None


def _longest_turn(turned: np.ndarray) -> float:
    """The largest heading change (rad) in one direction: consecutive turns of one sign, the
    straight commands between them included."""
    best = run = 0.0
    for a in turned:
        if a != 0.0 and run != 0.0 and (a > 0) != (run > 0):
            run = 0.0
        run += a
        best = max(best, abs(run))
    return best


def _polyline(pts) -> float:
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:-1], pts[1:], strict=True))


def _trimmed(route: Route, length: float, control_dt: float) -> Route:
    """``route``'s commands cut after ``length`` m, in whole control periods (so up to one
    period's distance short of it)."""
    cmds, done = [], 0.0
    for v, w, d in route.commands:
        if done + v * d < length - 1e-9:
            cmds.append((v, w, d))
            done += v * d
            continue
        periods = max(1, math.floor((length - done) / (v * control_dt) + 1e-9))
        cmds.append((v, w, periods * control_dt))
        break
    return Route(route.name, route.start, cmds)


class _Memo:
    """``world`` with its occupancy grids kept, so that retries plan without rebuilding them
    (the grids of the last world used, held while the world lives)."""

    _last: tuple = (None, {})

    def __init__(self, world):
        self._world = world
        self._boxes = np.asarray([(b.xmin, b.xmax, b.ymin, b.ymax) for b in world.obstacles],
                                 float).reshape(-1, 4)
        ref, grids = _Memo._last
        if ref is None or ref() is not world:
            _Memo._last = (weakref.ref(world), {})

    def __getattr__(self, name):
        return getattr(self._world, name)

    def is_free(self, x: float, y: float, radius: float = 0.0) -> bool:
        """``world.is_free``, all boxes at once."""
        if not self._world.inside(x, y, radius):
            return False
        b = self._boxes
        dx = np.maximum(np.maximum(b[:, 0] - x, 0.0), x - b[:, 1])
        dy = np.maximum(np.maximum(b[:, 2] - y, 0.0), y - b[:, 3])
        return bool((np.hypot(dx, dy) > radius).all())

    def occupancy(self, resolution: float = 0.05, inflate: float = 0.0):
        grids = _Memo._last[1]
        k = (float(resolution), float(inflate))
        if k not in grids:
            grids[k] = occupancy(self._world, *k)
        return grids[k]


def occupancy(world, resolution: float = 0.05, inflate: float = 0.0):
    """``world.occupancy(resolution, inflate)``, the same grid, each box evaluated only on the
    cells within its footprint grown by ``inflate`` plus one cell (the others are farther)."""
    if resolution <= 0 or inflate < 0:
        return world.occupancy(resolution, inflate=inflate)   # its own one-line errors
    xmin, xmax, ymin, ymax = world.bounds
    nx = int(np.ceil((xmax - xmin) / resolution))
    ny = int(np.ceil((ymax - ymin) / resolution))
    xs = xmin + (np.arange(nx) + 0.5) * resolution
    ys = ymin + (np.arange(ny) + 0.5) * resolution
    X, Y = np.meshgrid(xs, ys)
    grid = ((X < xmin + inflate) | (X > xmax - inflate) | (Y < ymin + inflate)
            | (Y > ymax - inflate))
    reach = inflate + resolution
    for b in world.obstacles:
        j0, j1 = np.searchsorted(xs, [b.xmin - reach, b.xmax + reach])
        i0, i1 = np.searchsorted(ys, [b.ymin - reach, b.ymax + reach])
        if j0 >= j1 or i0 >= i1:
            continue
        x, y = X[i0:i1, j0:j1], Y[i0:i1, j0:j1]
        dx = np.maximum(np.maximum(b.xmin - x, 0.0), x - b.xmax)
        dy = np.maximum(np.maximum(b.ymin - y, 0.0), y - b.ymax)
        grid[i0:i1, j0:j1] |= np.hypot(dx, dy) <= inflate
    return grid, (xmin, ymin), resolution


def random_route(world, seed, length=None, *, speed: float = V_TRAIN, key: str = "route",
                 control_dt: float = 0.1, robot_radius: float = ROBOT_RADIUS,
                 clearance: float = RANDOM_CLEARANCE) -> Route:
    """A random route in ``world`` drawn from the integer ``seed``, reproducibly.

    The length L is drawn uniformly from ``length`` (m: a number, a [min, max] range, or None
    for the world's default, :func:`length_range`) and rounded to 1 cm. Waypoints (rounded to
    1 cm, :func:`_waypoints`) start at a free point and turn 20-90° either way;
    ``plan_route`` plans them at ``speed`` and the commands are cut after L m in whole control
    periods (a number gives up to ``speed * control_dt`` m less). The route is kept if it
    stays ``clearance`` m clear of every obstacle with the robot's footprint
    (``robot_radius``), does not cross itself, turns both ways (>= 15° each) and never more
    than MAX_TURN_DEG in one direction (no loops), and is within the range; otherwise the
    next attempt draws again from ``numpy.random.default_rng([seed, attempt])``. Only a range
    the world cannot hold is refused (one line naming ``<key>.length``)."""
    lo, hi = check_random({"seed": seed, "length": length}, world, key)
    memo = _Memo(world)
    for attempt in range(RANDOM_ATTEMPTS):
        rng = np.random.default_rng([int(seed), attempt])
        target = round(float(rng.uniform(lo, hi)), 2)
        pts = _waypoints(rng, world, target, robot_radius + clearance + 0.03)
        if pts is None:
            continue
        try:
            planned = plan_route(memo, pts, speed=speed, name=RANDOM, clearance=clearance,
                                 control_dt=control_dt, robot_radius=robot_radius)
        except (ValueError, RuntimeError):
            continue
        route = _trimmed(planned, target, control_dt)
        slack = speed * control_dt if lo == hi else 0.0    # a length: up to one period short
        if not lo - slack - 1e-6 <= route.length() <= hi + 1e-6:
            continue
        poses = replay(route.start, route.commands, step=0.01)
        if clearance_along(world, poses).min() < robot_radius + clearance:
            continue
        if _crosses(poses[::4, :2]):
            continue
        turned = np.asarray([w * d for _, w, d in route.commands])
        if turned[turned > 0].sum() < math.radians(15) or -turned[turned < 0].sum() < \
                math.radians(15) or _longest_turn(turned) > math.radians(MAX_TURN_DEG):
            continue
        return route
    shown = [lo, hi] if lo != hi else lo
    raise fail(f"{key}.length", shown if length is not None else None,
               f"a length range that world.name={world.name} (world.seed={world.seed}) can "
               f"hold: no route of {lo:g}-{hi:g} m found in {RANDOM_ATTEMPTS} draws")

