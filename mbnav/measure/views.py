"""Image statistics of a world's rendered views: RIDF, TIDF and the training views of a route.

What each curve is (grey levels are the 0-255 values of the views):

* :func:`ridf`: rotational image-difference function, the RMS grey-level difference between the
  view at a pose and the views turned on the spot by each angle (degrees, counter-clockwise
  positive).
* :func:`tidf`: translational image-difference function, the same for the views moved along the
  heading by each offset (m; positive = forward, negative = backward).

Views are measured as the robot sees them: the simulator's RGB render through
:meth:`mbnav.nav.vision.Vision.process` (33x33 grey, 7x7 box blur by default).
:func:`world_stats` gathers everything for a world, a seed and a route (the training views of
:func:`mbnav.nav.training.train`): these curves and the numbers of
:mod:`mbnav.analysis.imagestats` (spectrum slope, contrast, half-width), which are pure functions
of the views. The reference set of natural photographs is :mod:`mbnav.measure.photos`.

:mod:`mbnav.sim` (PyBullet) is imported only inside :func:`world_stats`; the other functions
take a built simulation.
"""

from __future__ import annotations

import math

import numpy as np

from mbnav import DEFAULT_WORLD
from mbnav.analysis.imagestats import (
    at_distance,
    half_width,
    mean_spectrum,
    rms_difference,
    view_stats,
)
from mbnav.config import fail

#: Default turns of :func:`world_stats` (degrees): -180 ... 180 in 5-degree steps, 1-degree steps
#: within ±20 degrees (the RIDF's trough is about ±10 degrees wide at half depth).
ANGLES_DEG = tuple(sorted(set(range(-180, 181, 5)) | set(range(-20, 21))))
#: Default moves along the heading of :func:`world_stats` (m): -1.0 ... 1.0 in 5-cm steps.
OFFSETS_M = tuple(round(0.05 * i, 2) for i in range(-20, 21))


def _view(sim, vision, x: float, y: float, theta: float) -> np.ndarray:
    """``vision.process(sim.render_at(x, y, θ))`` (render_at avoids TinyRenderer's one hang)."""
    return vision.process(sim.render_at(x, y, theta))


def _values(name: str, values, unit: str) -> np.ndarray:
    """``values`` as a (K,) float array; ValueError unless a non-empty 1-D list of numbers."""
    try:
        a = np.asarray(values, float) if np.ndim(values) == 1 else None
    except (TypeError, ValueError):
        a = None
    if a is None or a.size == 0 or not np.isfinite(a).all():
        raise fail(name, values, f"a non-empty 1-D list of finite numbers ({unit})")
    return a


def ridf(sim, x: float, y: float, theta: float, vision, angles_deg) -> np.ndarray:
    """Rotational image-difference function at the pose (x m, y m, θ rad).

    Returns (len(angles_deg),) float: the RMS grey-level difference between
    ``vision.process(sim.render_at(x, y, θ))`` and the view at θ + each angle (degrees,
    counter-clockwise positive). 0 at angle 0.
    """
    angles = _values("angles_deg", angles_deg, "degrees")
    ref = _view(sim, vision, x, y, theta)
    return np.array([rms_difference(ref, _view(sim, vision, x, y, theta + a))
                     for a in np.radians(angles)])


def tidf(sim, x: float, y: float, theta: float, vision, offsets_m) -> np.ndarray:
    """Translational image-difference function at the pose (x m, y m, θ rad).

    Returns (len(offsets_m),) float: the RMS grey-level difference between the view at the pose
    and the view at (x + d·cos θ, y + d·sin θ), heading θ kept, for each offset d (m; positive
    moves forward along the heading, negative backward). NaN where the robot's footprint
    (radius ``sim.robot.base_radius``) at the moved pose is not free floor
    (``sim.world.is_free``). 0 at offset 0.
    """
    offsets = _values("offsets_m", offsets_m, "m")
    ref = _view(sim, vision, x, y, theta)
    c, s, rad = math.cos(theta), math.sin(theta), sim.robot.base_radius
    out = np.full(len(offsets), np.nan)
    for i, d in enumerate(offsets):
        px, py = x + d * c, y + d * s
        if sim.world.is_free(px, py, rad):
            out[i] = rms_difference(ref, _view(sim, vision, px, py, theta))
    return out


def training_views(training, vision, sim=None) -> np.ndarray:
    """The full (N, size, size) uint8 views of a :class:`mbnav.nav.training.Training`'s snapshots.

    Put together from the stored left and right fields when they cover every column (the default
    fields: left columns 0-21, right 11-32), else rendered at ``training.snapshot_poses`` with
    ``sim`` (the same images: the camera does not see the robot).
    """
    n, size, w = len(training.snapshot_poses), vision.size, vision.field_width
    left, right = vision.columns["left"], vision.columns["right"]
    if (training.views_left is not None and training.views_right is not None and left == 0
            and right + w == size and right <= w):
        lv = training.views_left.reshape(n, size, w)
        rv = training.views_right.reshape(n, size, w)
        return np.ascontiguousarray(np.concatenate([lv, rv[:, :, w - right:]], axis=2))
    if sim is None:
        raise fail("sim", sim, "a Simulation to render the views (the stored fields do not "
                   "cover every column)")
    return np.array([_view(sim, vision, *p) for p in training.snapshot_poses], np.uint8)


def unblurred(vision):
    """The same pipeline as ``vision`` without the box blur (``blur=1``): resize and grey only."""
    return type(vision)(**{**vision.settings(), "blur": 1})


def world_stats(world_name: str = DEFAULT_WORLD, world_seed: int = 0, route_name: str = "paper",
                *, angles_deg=ANGLES_DEG, offsets_m=OFFSETS_M, n_views: int | None = None,
                v_train: float | None = None, snapshot_interval: float = 0.5,
                vision=None, cache_dir=None, world_options: dict | None = None) -> dict:
    """Image statistics of a route's training views in one world.

    Builds ``mbnav.sim.Simulation(world_seed, world=world_name)`` (conf/config.yaml's camera and
    robot), trains ``route_name`` with :func:`mbnav.nav.training.train` (at ``v_train`` m/s, None:
    the route's own speed, 0.348 m/s for ``paper``; a view every ``snapshot_interval`` s, so 25
    views for ``paper``) and measures the views of the snapshots (the first ``n_views`` if given).

    Returns a dict: ``world``, ``world_seed``, ``route``, ``views`` (N, size, size) uint8,
    ``poses`` (N, 3), the :func:`~mbnav.analysis.imagestats.view_stats` keys (``slope_mean``,
    ``slope_sd``, ``contrast_mean``, ...), ``angles_deg``, ``ridf`` (N, A) and ``ridf_mean`` (A,),
    ``offsets_m``, ``tidf`` (N, D) and ``tidf_mean`` (D,, NaN-skipping mean over the poses),
    ``spectrum_freqs`` and ``spectrum_mean`` (:func:`~mbnav.analysis.imagestats.mean_spectrum` of
    the views); the same views without the blur (:func:`unblurred`, rendered at the same poses):
    ``views_unblurred``, ``slope_mean_unblurred``, ``slope_sd_unblurred``,
    ``spectrum_mean_unblurred``; and the numbers ``ridf_half_width_deg``
    (:func:`~mbnav.analysis.imagestats.half_width` of ``ridf_mean``, against the turn of 90°),
    ``ridf_90`` (grey levels), ``tidf_0.1`` and ``tidf_0.5``
    (:func:`~mbnav.analysis.imagestats.at_distance` of ``tidf_mean``, grey levels).
    """
    from mbnav.nav.routes import resolve_route
    from mbnav.nav.training import train
    from mbnav.nav.vision import Vision
    from mbnav.sim import Simulation

    vision = Vision() if vision is None else vision
    with Simulation(world_seed, world=world_name, world_options=world_options) as sim:
        route = resolve_route(route_name, sim.world)  # scripted, or planned on this world
        route = route if v_train is None else route.scaled(v_train)
        training = train(sim, route, vision, snapshot_interval, cache_dir)
        views, poses = training_views(training, vision, sim), training.snapshot_poses
        if n_views is not None:
            views, poses = views[:n_views], poses[:n_views]
        sharp = unblurred(vision)
        views_sharp = np.array([_view(sim, sharp, *p) for p in poses], np.uint8)
        r = np.array([ridf(sim, *p, vision, angles_deg) for p in poses])
        t = np.array([tidf(sim, *p, vision, offsets_m) for p in poses])
    out = {"world": world_name, "world_seed": int(world_seed), "route": route_name,
           "views": views, "poses": poses, **view_stats(views), "views_unblurred": views_sharp,
           **{f"{k}_unblurred": v for k, v in view_stats(views_sharp).items()
              if k.startswith("slope")},
           "angles_deg": np.asarray(angles_deg, float), "ridf": r, "ridf_mean": r.mean(axis=0),
           "offsets_m": np.asarray(offsets_m, float), "tidf": t,
           "tidf_mean": _nanmean0(t), **mean_spectrum(views),
           "spectrum_mean_unblurred": mean_spectrum(views_sharp)["spectrum_mean"]}
    a = out["angles_deg"]
    out["ridf_half_width_deg"] = half_width(a, out["ridf_mean"])
    out["ridf_90"] = float(np.nanmean(out["ridf_mean"][np.isclose(np.abs(a), 90)])) \
        if np.isclose(np.abs(a), 90).any() else math.nan
    out["tidf_0.1"] = at_distance(out["offsets_m"], out["tidf_mean"], 0.1)
    out["tidf_0.5"] = at_distance(out["offsets_m"], out["tidf_mean"], 0.5)
    return out


def _nanmean0(a: np.ndarray) -> np.ndarray:
    """Mean over axis 0 skipping NaN; NaN (without a warning) where a column is all NaN."""
    ok = np.isfinite(a)
    n = ok.sum(axis=0)
    s = np.where(ok, a, 0.0).sum(axis=0)
    return np.where(n > 0, s / np.maximum(n, 1), np.nan)
