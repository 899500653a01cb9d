"""Top-down map of a world from its ``world.json`` (``World.to_dict()`` plus route start/end).

Expected keys (tolerant of small variations): ``bounds`` = [xmin, xmax, ymin, ymax] (inner faces
of the outer walls), ``obstacles`` = list of boxes with ``name, xmin, xmax, ymin, ymax, zmax, rgb``,
and the route's ``start`` / ``end`` either at top level or under ``route``.

``frame``: ``"world"`` draws world (x, y); ``"paper"`` draws (y, −x), the frame of the paper's
figures (its start (−0.20, 1.00) is world (−1.0, −0.2)), so a plot can be laid beside its Fig. 3.

>>> to_frame(-1.0, -0.2, "paper")
(-0.2, 1.0)
"""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.patches import Circle, Rectangle

from mbnav.config import CHOICES, fail

FRAMES = CHOICES["frame"]
AXIS_LABELS = {"world": ("x (m)", "y (m)"), "paper": ("world y (m)", "world −x (m)")}


def to_frame(x, y, frame: str = "world"):
    """World coordinates (scalars or arrays) in ``frame``: (x, y), or (y, −x) for "paper"."""
    if frame == "world":
        return x, y
    if frame == "paper":
        return y, -x
    raise fail("frame", frame, f"one of {list(FRAMES)}")


def _box(b: dict | list) -> tuple[float, float, float, float, tuple | None]:
    if isinstance(b, dict):
        rgb = b.get("rgb") or b.get("color")
        return float(b["xmin"]), float(b["xmax"]), float(b["ymin"]), float(b["ymax"]), rgb
    return float(b[1]), float(b[2]), float(b[3]), float(b[4]), (b[6] if len(b) > 6 else None)


def world_bounds(world: dict) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the world; ValueError if the dict has none."""
    b = world.get("bounds")
    if isinstance(b, dict):
        b = [b["xmin"], b["xmax"], b["ymin"], b["ymax"]]
    if b is None or len(b) != 4:
        raise fail("world bounds", b, "[xmin, xmax, ymin, ymax]")
    return tuple(float(v) for v in b)


def route_endpoints(world: dict) -> tuple[tuple | None, tuple | None]:
    """Route (start, end) as (x, y[, θ]) tuples, or None where ``world.json`` lacks them."""
    src = world.get("route") if isinstance(world.get("route"), dict) else world
    start, end = src.get("start", world.get("route_start")), src.get("end", world.get("route_end"))
    return (tuple(start) if start is not None else None, tuple(end) if end is not None else None)


def frame_rect(x0, x1, y0, y1, frame: str) -> tuple[float, float, float, float]:
    """An axis-aligned box (x0, x1, y0, y1) in ``frame``, as (left, right, bottom, top)."""
    (a0, b0), (a1, b1) = to_frame(x0, y0, frame), to_frame(x1, y1, frame)
    return min(a0, a1), max(a0, a1), min(b0, b1), max(b0, b1)


def draw_world(ax: Axes, world: dict, success_radius: float | None = None,
               frame: str = "world") -> Axes:
    """Draw walls (outline), furniture (filled, its own grey/colour) and route ends on ``ax``.

    Furniture patches carry ``gid="obstacle"``; the start is a green triangle, the end a red
    star, and ``success_radius`` (m) draws the success circle around the end. ``frame``: see the
    module docstring.
    """
    xmin, xmax, ymin, ymax = frame_rect(*world_bounds(world), frame)
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=2.0,
                           ec="black", gid="walls"))
    for b in world.get("obstacles", []):
        x0, x1, y0, y1, rgb = _box(b)
        x0, x1, y0, y1 = frame_rect(x0, x1, y0, y1, frame)
        face = tuple(rgb[:3]) if rgb is not None else (0.6, 0.6, 0.6)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc=face, ec="0.3", lw=0.5,
                               alpha=0.5, gid="obstacle"))
    start, end = route_endpoints(world)
    if start is not None:
        ax.plot(*to_frame(float(start[0]), float(start[1]), frame), marker="^", color="green",
                ms=9, ls="none", label="start", zorder=5)
    if end is not None:
        end = to_frame(float(end[0]), float(end[1]), frame)
        ax.plot(*end, marker="*", color="red", ms=12, ls="none", label="route end", zorder=5)
        if success_radius:
            ax.add_patch(plt_circle(end, success_radius))
    pad = 0.2
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(AXIS_LABELS[frame][0])
    ax.set_ylabel(AXIS_LABELS[frame][1])
    return ax


def plt_circle(centre: tuple, radius: float):
    """Dashed success circle of ``radius`` metres around ``centre``."""
    return Circle((centre[0], centre[1]), radius, fill=False, ls="--", ec="red", lw=1.0,
                  gid="success_radius")
