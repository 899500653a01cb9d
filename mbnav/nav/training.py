"""Training: drive a route once under manual commands and store the fields of a view every 0.5 s.

The robot starts at ``route.start`` and runs ``round(route.duration() / control_dt)`` control
periods; at step k (t_k = k·control_dt) it applies the command active at t_k + control_dt/2.
Snapshots are the middle fields at t = 0, Δ, 2Δ, ... (Δ = ``snapshot_interval``, a multiple of
control_dt) up to the end, so a 12.0 s route gives 25 views; a route with ``last_view`` set stops
there (the paper's 12.5 s route: t = 0 ... 12.0 s, 25 views at Δ = 0.5 s, 121 at Δ = 0.1 s).
The left and right fields of the same snapshots are kept too (``views_left``, ``views_right``).
A route that touches anything but the floor, or whose footprint leaves the world, raises
ValueError.

Training is deterministic, so with ``cache_dir`` the result is stored in
``cache_dir/training_<key>.npz`` keyed by a SHA-256 of the simulation settings, the route, the
vision settings and Δ; the file is written atomically (:mod:`mbnav.io`), and one that does not
read back whole (truncated, corrupt) is said on the log and rebuilt.

:func:`teach` resets a model and teaches it the view sets its readout names in ``inputs``
(an optional member of the Readout protocol, :mod:`mbnav.models.protocols`; default: the middle
fields), e.g. lateral fields or middle fields rendered turned by ±δ at the
snapshot poses (:meth:`Training.view_set`; turned renders are made once per Training).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mbnav.config import fail, fence, invalid
from mbnav.io import atomic_save_npz, load_npz
from mbnav.nav.geometry import polyline_length
from mbnav.nav.route import Route
from mbnav.nav.vision import Vision

CACHE_VERSION = 2
log = logging.getLogger(__name__)


@dataclass
class Training:
    route: Route
    views: np.ndarray           # (N, n_pn) uint8 middle fields
    snapshot_poses: np.ndarray  # (N, 3) x, y, θ
    path: np.ndarray            # (T + 1, 4) t, x, y, θ every control period
    views_left: np.ndarray | None = None   # (N, n_pn) uint8 left fields of the same snapshots
    views_right: np.ndarray | None = None  # (N, n_pn) uint8 right fields
    _turned: dict = field(default_factory=dict, repr=False)  # (field, δ) -> rendered views

    def view_set(self, name: str, offset_deg: float = 0.0, sim=None, vision=None) -> np.ndarray:
        """Field ``name`` ("left", "middle", "right") of each snapshot, the camera turned by
        ``offset_deg`` (counter-clockwise positive); turned views need ``sim`` and ``vision``."""
        if name not in ("left", "middle", "right"):
            raise fail("field", name, "left, middle or right")
        if offset_deg == 0.0:
            out = {"middle": self.views, "left": self.views_left, "right": self.views_right}[name]
            if out is not None:
                return out
        key = (name, float(offset_deg))
        if key not in self._turned:
            if sim is None or vision is None:
                raise fail("sim", sim, f"a Simulation (with vision) to render the {name} "
                           f"fields turned by {offset_deg} deg", as_typed=True)
            th = np.radians(offset_deg)
            self._turned[key] = np.array([vision.fields(sim.render_at(x, y, t + th))[name]
                                          for x, y, t in self.snapshot_poses], np.uint8)
        return self._turned[key]

    @property
    def length(self) -> float:
        """Length of the driven path (m)."""
        return polyline_length(self.path[:, 1:3])

    @property
    def end(self) -> tuple[float, float]:
        return float(self.path[-1, 1]), float(self.path[-1, 2])

    @property
    def start(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.path[0, 1:4])


def cache_key(sim, route: Route, vision: Vision, snapshot_interval: float) -> str:
    blob = json.dumps({"sim": sim.settings(), "route": route.to_dict(), "vision": vision.settings(),
                       "snapshot_interval": snapshot_interval, "version": CACHE_VERSION},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _drive(sim, route: Route, vision: Vision, every: int):
    n_steps = int(round(route.duration() / sim.control_dt))
    sim.reset(*route.start)
    dt, rad = sim.control_dt, sim.robot.base_radius
    path, views, poses = [], {"left": [], "middle": [], "right": []}, []
    for k in range(n_steps + 1):
        x, y, th = sim.pose()
        path.append((k * dt, x, y, th))
        if not sim.world.inside(x, y, rad):
            raise invalid("route", route.name, f"it leaves the world at t={k * dt:.1f} s, "
                          f"pose ({x:.2f}, {y:.2f}); must stay inside {sim.world.bounds}")
        if k % every == 0 and (route.last_view is None or k * dt <= route.last_view + 1e-9):
            for name, f in vision.fields(sim.render()).items():
                views[name].append(f)
            poses.append((x, y, th))
        if k == n_steps:
            break
        hit = sim.step(*route.command_at((k + 0.5) * dt))
        if hit:
            raise invalid("route", route.name, f"it collides with {', '.join(hit)} at "
                          f"t={(k + 1) * dt:.1f} s; must be collision-free")
    return {k: np.array(v, np.uint8) for k, v in views.items()}, np.array(poses), np.array(path)


def train(sim, route: Route, vision: Vision, snapshot_interval: float = 0.5,
          cache_dir: str | os.PathLike | None = None) -> Training:
    """Drive ``route`` in ``sim`` and return its :class:`Training` (from the cache when present)."""
    every = fence("trial.snapshot_interval", snapshot_interval, "snapshot_interval") \
        / sim.control_dt
    if abs(every - round(every)) > 1e-6:
        raise fail("snapshot_interval", snapshot_interval, "a positive multiple of "
                   f"control_dt={sim.control_dt}", as_typed=True)
    path = None
    if cache_dir is not None:
        path = Path(cache_dir) / f"training_{cache_key(sim, route, vision, snapshot_interval)}.npz"
        if path.exists():
            try:
                f = load_npz(path)
                return Training(route, f["views"], f["snapshot_poses"], f["path"],
                                f["views_left"], f["views_right"])
            except (ValueError, KeyError) as err:   # truncated, corrupt or foreign file
                log.warning("training cache %s is unreadable (%s); rebuilding it", path,
                            str(err).splitlines()[0] if str(err) else type(err).__name__)
    views, poses, trail = _drive(sim, route, vision, int(round(every)))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_save_npz(path, {"views": views["middle"], "views_left": views["left"],
                               "views_right": views["right"], "snapshot_poses": poses,
                               "path": trail}, compressed=False)
    return Training(route, views["middle"], poses, trail, views["left"], views["right"])


def teach(model, training: Training, sim=None, vision=None) -> None:
    """``model.reset()``, then teach it: the middle fields by default, or for a readout with
    ``inputs = ((field, offset_deg), ...)`` (the optional member of the Readout protocol,
    :func:`mbnav.models.protocols.readout_inputs`) one encoded view set per entry,
    ``readout.learn(encode(set_1), encode(set_2), ...)``."""
    from mbnav.models.protocols import readout_inputs

    model.reset()
    inputs = readout_inputs(getattr(model, "readout", None))
    if inputs is None:
        model.learn(training.views)
        return
    model.readout.learn(*[model.encode(training.view_set(name, off, sim, vision))
                          for name, off in inputs])
