"""Pure pursuit for the route planner: commands (v, ω, dt) that track a polyline.

A unicycle  ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω  at constant v = ``speed`` tracks the polyline: every
control period the goal point g lies a look-ahead L further along the path than the robot's
projection, and
   ω = v·κ,  κ = clip(2 sin(β) / L, −κ_max, κ_max),  β = bearing of g relative to the heading.
Each period is integrated exactly (circular arc, :func:`mbnav.nav.geometry.integrate`), so the
commands replay the same path (:func:`replay`). ω is rounded to OMEGA_STEP, and :func:`merge`
joins equal consecutive commands.
"""

from __future__ import annotations

import math

import numpy as np

from mbnav.nav.geometry import Polyline, integrate

MAX_CURVATURE = 1.1  # 1/m: preferred turning radius >= 0.9 m (the scripted paper route's turn)
GOAL_TOLERANCE = 0.08  # m: a route ends only when it passes this close to the last waypoint
OMEGA_STEP = 0.01  # rad/s: ω is rounded to this grid so that straight stretches merge


def replay(start, commands, step: float = 0.02) -> np.ndarray:
    """Integrate (v, ω, duration) commands from ``start`` = (x, y, θ); returns (T, 3) poses
    sampled at most ``step`` metres (and 0.05 rad) apart, first row = start."""
    x, y, th = start
    out = [(x, y, th)]
    for v, w, dur in commands:
        n = max(1, int(math.ceil(max(abs(v) * dur / step, abs(w) * dur / 0.05))))
        for _ in range(n):
            x, y, th = integrate(x, y, th, v, w, dur / n)
            out.append((x, y, th))
    return np.asarray(out, dtype=float)


def pursue(polyline: np.ndarray, start, speed: float, control_dt: float, lookahead: float,
           max_curvature: float = MAX_CURVATURE) -> list:
    """Pure-pursuit commands [(v, ω, control_dt), ...] along ``polyline`` (K, 2) from ``start``.

    Stops at the period that leaves the robot closest to the polyline's last point, once that is
    within max(v·dt, GOAL_TOLERANCE) of it (a wider pass keeps pursuing, i.e. circles back).
    Raises RuntimeError if the end is not reached within 3× the nominal time plus 60 s.
    """
    path = Polyline(np.asarray(polyline, float))
    goal = path.pts[-1]
    x, y, th = start
    s = 0.0
    step = speed * control_dt
    max_steps = int(3 * path.length / step + 60.0 / control_dt)
    cmds = []
    for _ in range(max_steps):
        s = path.project(np.array([x, y]), s, s + 2 * step + 0.2)
        dist_goal = math.hypot(goal[0] - x, goal[1] - y)
        g = path.point(s + lookahead)
        beta = math.atan2(g[1] - y, g[0] - x) - th
        ld = max(math.hypot(g[0] - x, g[1] - y), 1e-9)
        if math.cos(beta) < 0.0:  # goal point behind: turn as hard as allowed toward it
            kappa = math.copysign(max_curvature, math.sin(beta) or 1.0)
        else:
            kappa = float(np.clip(2.0 * math.sin(beta) / ld, -max_curvature, max_curvature))
        omega = round(round(speed * kappa / OMEGA_STEP) * OMEGA_STEP, 6) + 0.0
        nx_, ny_, nth = integrate(x, y, th, speed, omega, control_dt)
        if (dist_goal <= max(step, GOAL_TOLERANCE) and path.length - s <= lookahead
                and math.hypot(goal[0] - nx_, goal[1] - ny_) >= dist_goal):
            return cmds  # near the goal and the next period would move away from it: stop
        cmds.append((speed, omega, control_dt))
        x, y, th = nx_, ny_, nth
    raise RuntimeError(f"pure pursuit did not reach the goal {tuple(goal)} in {max_steps} periods")


def merge(commands: list) -> list:
    """Merge consecutive commands with equal (v, ω) by summing their durations."""
    out = []
    for v, w, dt in commands:
        if out and out[-1][0] == v and out[-1][1] == w:
            out[-1] = (v, w, out[-1][2] + dt)
        else:
            out.append((v, w, dt))
    return [(v, w, round(dt, 9)) for v, w, dt in out]
