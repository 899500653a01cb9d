"""Route generator: waypoints through free space -> manual (v, ω, dt) training commands.

Pipeline, for waypoints p_0 … p_n (world frame, metres):

1. **Grid.** ``world.occupancy(resolution, inflate=robot_radius + c)`` marks every cell the
   robot's *centre* must avoid (configuration space). The plan is tried first with a wide margin
   c = PREFERRED_CLEARANCE (paths centred in doorways) unless that disconnects the waypoints,
   lengthens the path by more than DETOUR_LIMIT or fails the check (5.); then c = ``clearance``.
2. **A\\*** per leg p_{i-1} → p_i (mbnav.nav.grid_search), 8-connected, octile heuristic;
   diagonal moves may not cut an occupied corner.
3. **Shortcutting** of each leg's cell path by line of sight (mbnav.nav.grid_search). Legs stay
   joined at the waypoints, so the polyline passes through every waypoint.
4. **Curvature-limited following** by pure pursuit at constant v = ``speed``
   (mbnav.nav.pursuit), each control period integrated exactly (circular arc), so the commands
   replay the same path. The route ends at the control period that brings the robot closest to
   the last waypoint.
5. **Check.** The integrated path is sampled every ≤ 2 cm and every sample must satisfy
   ``world.is_free(x, y, robot_radius)``. Several (look-ahead, κ_max) settings are tried in order
   (``CANDIDATES``); the first keeping robot_radius + clearance/2 from all obstacles is used, else
   the collision-free one with the largest clearance, else ``RuntimeError``.

Equal consecutive commands are merged: (v, ω, k·dt).  ω is rounded to 0.01 rad/s (a heading
error of 0.01 rad per second of driving, corrected by the pursuit), so straight stretches merge.
"""

from __future__ import annotations

import math

import numpy as np

from mbnav.config import fail, invalid
from mbnav.nav.geometry import polyline_length
from mbnav.nav.grid_search import astar, shortcut
from mbnav.nav.pursuit import merge, pursue, replay

ROBOT_RADIUS = 0.28  # m, Simulation(base_radius=0.28)
GRID_RESOLUTION = 0.05  # m per occupancy cell
# (look-ahead m, max curvature 1/m) tried in this order; the first whose path keeps
# robot_radius + clearance/2 from every obstacle wins, else the one with the largest clearance.
# Gentle settings first: a familiarity-steered robot lags the route heading on a turn by about
# v_test / (R·α·slope) (see mbnav.fitness.signal_slope), so wide turns are easier to follow;
# tighter ones (R = 0.55, 0.4, 0.25 m) only where the gentle ones would touch something.
CANDIDATES = ((1.0, 1.1), (0.75, 1.1), (1.0, 1.4), (0.75, 1.4),
              (0.75, 1.8), (0.5, 1.8), (1.0, 1.8), (0.35, 1.8),
              (0.75, 2.5), (0.5, 2.5), (1.0, 2.5), (0.35, 2.5), (0.25, 2.5),
              (0.35, 4.0), (0.25, 4.0), (0.15, 4.0))
# The grid path first keeps robot_radius + PREFERRED_CLEARANCE from obstacles (0.46 m: centred in
# a 1.0 m doorway, ±0.22 m of lateral slack for the robot); where that disconnects a leg or fails
# the check, it falls back to robot_radius + clearance.
PREFERRED_CLEARANCE = 0.18
DETOUR_LIMIT = 1.2  # ... unless the wide-margin path is more than 20 % longer

# --------------------------------------------------------------------------- world interface
def _fmt(p) -> str:
    return f"({p[0]:.3g}, {p[1]:.3g})"


def _to_cell(p, origin, res, shape):
    """World (x, y) -> grid (row, col); row index grows with y, col with x."""
    j = int(math.floor((p[0] - origin[0]) / res))
    i = int(math.floor((p[1] - origin[1]) / res))
    return min(max(i, 0), shape[0] - 1), min(max(j, 0), shape[1] - 1)


def _to_xy(cell, origin, res):
    return origin[0] + (cell[1] + 0.5) * res, origin[1] + (cell[0] + 0.5) * res


def _nearest_free_cell(grid, cell, max_cells: int):
    """The free cell closest to ``cell`` within a (2·max_cells+1)² window, or None."""
    i0, j0 = cell
    lo_i, lo_j = max(0, i0 - max_cells), max(0, j0 - max_cells)
    win = grid[lo_i:i0 + max_cells + 1, lo_j:j0 + max_cells + 1]
    free = np.argwhere(~win)
    if len(free) == 0:
        return None
    d = np.hypot(free[:, 0] + lo_i - i0, free[:, 1] + lo_j - j0)
    k = int(np.argmin(d))
    return int(free[k, 0] + lo_i), int(free[k, 1] + lo_j)


def _check_waypoints(world, waypoints, robot_radius):
    pts = [tuple(map(float, p)) for p in waypoints]
    if len(pts) < 2:
        raise invalid("waypoints", waypoints, "must hold at least 2 (x, y) points")
    xmin, xmax, ymin, ymax = world.bounds
    for k, (x, y) in enumerate(pts):
        name, at = f"waypoints[{k}]", _fmt((x, y))
        if not (math.isfinite(x) and math.isfinite(y)):
            raise fail(name, at, "finite", as_typed=True)
        if not (xmin < x < xmax and ymin < y < ymax):
            raise invalid(name, at, f"outside the world, must lie in x in ({xmin:.3g}, "
                          f"{xmax:.3g}), y in ({ymin:.3g}, {ymax:.3g})", as_typed=True)
        if not world.is_free(x, y, robot_radius):
            hit = _named(world.blocking(x, y, robot_radius))
            raise invalid(name, at, f"inside furniture or a wall{f' ({hit})' if hit else ''}, "
                          f"must be a point where the robot (radius {robot_radius} m) is "
                          "collision-free", as_typed=True)
        if k and math.hypot(x - pts[k - 1][0], y - pts[k - 1][1]) < 1e-6:
            raise invalid(name, at, f"must differ from waypoints[{k - 1}]", as_typed=True)
    return pts


def _named(names, most: int = 3) -> str:
    """``names`` (in order, without repeats) as "a, b, c" (and "and N more")."""
    names = list(dict.fromkeys(names))
    text = ", ".join(names[:most])
    return text + (f" and {len(names) - most} more" if len(names) > most else "")


def _on_leg(world, a, b, radius: float, step: float = 0.05) -> list[str]:
    """Obstacles within ``radius`` of the straight segment a → b, in order along it."""
    n = max(2, int(math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / step)) + 1)
    out = []
    for t in np.linspace(0.0, 1.0, n):
        out += world.blocking(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), radius)
    return out


def _grid_polyline(world, pts, inflate, resolution):
    """A* + shortcutting on the inflated grid, leg by leg; returns the (K, 2) world polyline."""
    grid, origin, res = world.occupancy(resolution, inflate=inflate)
    grid = np.asarray(grid, bool)
    snap = int(math.ceil(inflate / res)) + 1
    cells = []
    for k, p in enumerate(pts):
        c = _to_cell(p, origin, res, grid.shape)
        c_free = c if not grid[c] else _nearest_free_cell(grid, c, snap)
        if c_free is None:
            raise invalid(f"waypoints[{k}]", _fmt(p), f"unreachable, must lie within "
                          f"{snap * res:.3g} m of space {inflate:.3g} m (robot radius + "
                          "clearance) from all obstacles", as_typed=True)
        cells.append(c_free)
    poly = [pts[0]]
    for k in range(1, len(pts)):
        leg = astar(grid, cells[k - 1], cells[k])
        if leg is None:
            hit = _named(_on_leg(world, pts[k - 1], pts[k], inflate))
            raise invalid(f"waypoints[{k}]", _fmt(pts[k]), f"unreachable from "
                          f"waypoints[{k - 1}]={_fmt(pts[k - 1])}"
                          f"{f' (the straight leg is blocked by {hit})' if hit else ''}; "
                          f"must be connected through free space {inflate:.3g} m (radius + "
                          "clearance) from obstacles", as_typed=True)
        inner = [_to_xy(c, origin, res) for c in shortcut(grid, leg)[1:-1]]
        poly.extend(inner)
        poly.append(pts[k])
    out = [poly[0]]
    for q in poly[1:]:  # drop zero-length segments (waypoint and its snapped cell coincide)
        if math.hypot(q[0] - out[-1][0], q[1] - out[-1][1]) > 1e-9:
            out.append(q)
    return np.asarray(out, float)


def clearance_along(world, poses: np.ndarray) -> np.ndarray:
    """Distance (m) from each pose's centre to the nearest obstacle footprint or outer wall."""
    xmin, xmax, ymin, ymax = world.bounds
    x, y = poses[:, 0], poses[:, 1]
    d = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y])
    for b in world.obstacles:
        dx = np.maximum(np.maximum(b.xmin - x, 0.0), x - b.xmax)
        dy = np.maximum(np.maximum(b.ymin - y, 0.0), y - b.ymax)
        d = np.minimum(d, np.hypot(dx, dy))
    return d


def _follow(world, poly, start, speed, control_dt, robot_radius, clearance):
    """Try the pursuit CANDIDATES; return the chosen merged commands (see module docstring)."""
    best, best_c = None, -math.inf
    for lookahead, kappa_max in CANDIDATES:
        try:
            cmds = merge(pursue(poly, start, speed, control_dt, lookahead, kappa_max))
        except RuntimeError:
            continue
        poses = replay(start, cmds)
        if not all(world.is_free(float(x), float(y), robot_radius) for x, y, _ in poses):
            continue
        c = float(clearance_along(world, poses).min())
        if c >= robot_radius + clearance / 2:
            return cmds
        if c > best_c:
            best, best_c = cmds, c
    if best is None:
        raise RuntimeError(f"plan_route: no pursuit setting in {CANDIDATES} (look-ahead m, "
                           f"max curvature 1/m) keeps the robot (radius {robot_radius} m) "
                           "collision-free; move waypoints away from obstacles and sharp turns")
    return best


def plan_route(world, waypoints, *, speed: float, name: str = "planned", heading=None,
               clearance: float = 0.1, control_dt: float = 0.1,
               robot_radius: float = ROBOT_RADIUS, resolution: float = GRID_RESOLUTION):
    """Plan a smooth collision-free route through ``waypoints`` and return it as training commands.

    Args:
        world: a ``mbnav.sim.World`` (``bounds``, ``occupancy``, ``is_free``).
        waypoints: [(x, y), ...], at least two, in metres; the route starts at the first and ends
            (within about speed·control_dt/2 plus a few cm of tracking error) at the last.
        speed: constant linear speed v (m/s) of every command.
        heading: initial heading θ (rad); None = toward the first segment of the planned path.
        clearance: extra margin (m) beyond ``robot_radius`` kept from obstacles by the grid path.
        control_dt: duration of one control period (s); every command lasts a multiple of it.

    Returns ``Route(name, start=(x0, y0, θ0), commands=[(v, ω, duration), ...])``.
    Raises ValueError naming the waypoint for points outside the world, inside furniture or
    unreachable, and the obstacles in the way (those the waypoint's disc overlaps, or those
    within robot radius + clearance of the straight unreachable leg); RuntimeError if no
    look-ahead gives a collision-free integrated path.
    """
    for pname, val in (("speed", speed), ("control_dt", control_dt),
                       ("robot_radius", robot_radius), ("resolution", resolution)):
        if not (isinstance(val, int | float) and math.isfinite(val) and val > 0):
            raise fail(pname, val, "a finite number > 0")
    if not (isinstance(clearance, int | float) and 0 <= clearance < 1.0):
        raise fail("clearance", clearance, "in [0, 1) m")
    if heading is not None and not (isinstance(heading, int | float) and math.isfinite(heading)):
        raise fail("heading", heading, "None or a finite angle (rad)")
    pts = _check_waypoints(world, waypoints, robot_radius)
    polys = [_grid_polyline(world, pts, robot_radius + clearance, resolution)]  # raises if bad
    if PREFERRED_CLEARANCE > clearance:
        try:
            wide = _grid_polyline(world, pts, robot_radius + PREFERRED_CLEARANCE, resolution)
            if polyline_length(wide) <= DETOUR_LIMIT * polyline_length(polys[0]):
                polys.insert(0, wide)
        except ValueError:
            pass
    for k, poly in enumerate(polys):  # the wide-margin path first, if it is no long detour
        th = heading
        if th is None:
            d = poly[1] - poly[0]
            th = math.atan2(d[1], d[0])
        start = (pts[0][0], pts[0][1], float(th))
        try:
            cmds = _follow(world, poly, start, float(speed), float(control_dt), robot_radius,
                           clearance)
            break
        except RuntimeError:
            if k == len(polys) - 1:
                raise
    from mbnav.nav.route import Route  # nav's route module

    return Route(name, start=start, commands=cmds)
