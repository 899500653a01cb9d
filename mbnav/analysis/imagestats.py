"""Measured image statistics of a world's views: amplitude spectrum, contrast, RIDF and TIDF.

What each number is (grey levels are the 0-255 values of the views):

* :func:`amplitude_slope`: the slope of the radially averaged amplitude spectrum in log-log
  coordinates (natural scenes give about -1; white noise 0; smoother images steeper).
* :func:`rms_contrast`: std / mean of the grey levels (dimensionless).
* :func:`ridf`: rotational image-difference function, the RMS grey-level difference between the
  view at a pose and the views turned on the spot by each angle (degrees, counter-clockwise
  positive).
* :func:`tidf`: translational image-difference function, the same for the views moved along the
  heading by each offset (m; positive = forward, negative = backward).

Views are measured as the robot sees them: the simulator's RGB render through
:meth:`mbnav.nav.vision.Vision.process` (33x33 grey, 7x7 box blur by default). The reference set
(:func:`reference_photos`) is natural photographs shipped inside scikit-image, cut into square
crops, resized to the camera's render size and passed through the same method, so its numbers are
measured exactly as the world's. :func:`world_stats` gathers everything for a world, a seed and a
route (the training views of :func:`mbnav.nav.training.train`).

Pure numpy and OpenCV at import; :mod:`mbnav.sim` (PyBullet) is imported only inside
:func:`world_stats`, scikit-image only inside :func:`reference_photos`.

>>> rng = np.random.default_rng(0)
>>> abs(amplitude_slope(rng.normal(128, 20, (64, 64)))) < 0.1   # white noise: a flat spectrum
True
>>> rms_contrast(np.full((33, 33), 100, np.uint8))
0.0
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from mbnav import DEFAULT_WORLD
from mbnav.config import fail

#: Default turns of :func:`world_stats` (degrees): -180 ... 180 in 5-degree steps, 1-degree steps
#: within ±20 degrees (the RIDF's trough is about ±10 degrees wide at half depth).
ANGLES_DEG = tuple(sorted(set(range(-180, 181, 5)) | set(range(-20, 21))))
#: Default moves along the heading of :func:`world_stats` (m): -1.0 ... 1.0 in 5-cm steps.
OFFSETS_M = tuple(round(0.05 * i, 2) for i in range(-20, 21))
#: Reference photographs: scikit-image loader, file in its data folder, RGB (else grey).
PHOTOS = {
    "astronaut": ("astronaut", "astronaut.png"),
    "camera": ("camera", "camera.png"),
    "coffee": ("coffee", "coffee.png"),
    "chelsea": ("chelsea", "chelsea.png"),
    "rocket": ("rocket", "rocket.jpg"),
    "stereo_motorcycle": ("stereo_motorcycle", "motorcycle_left.png"),
    "clock": ("clock", "clock_motion.png"),
    "coins": ("coins", "coins.png"),
    "grass": ("grass", "grass.png"),
    "gravel": ("gravel", "gravel.png"),
    "brick": ("brick", "brick.png"),
}
#: The reference set: photographs of scenes and objects, each taken whole (one square crop),
#: as a camera view is. The surface textures (grass, gravel, brick) fill the frame with one
#: fine pattern, so their slope is far flatter (about -0.3); they are reported apart.
SCENES = ("astronaut", "camera", "coffee", "chelsea", "rocket", "stereo_motorcycle", "clock",
          "coins")
SURFACES = ("grass", "gravel", "brick")


# ---- single images ---------------------------------------------------------------------------
def _grey(view, name: str = "view") -> np.ndarray:
    """``view`` as a float (N, N) array; ValueError unless it is square, 2-D, N >= 4, finite."""
    a = np.asarray(view)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] < 4:
        raise fail(f"{name}.shape", a.shape, "a square 2-D grey image (N, N) with N >= 4")
    a = a.astype(float)
    if not np.isfinite(a).all():
        raise fail(name, "an image with NaN or inf", "finite grey levels", as_typed=True)
    return a


def spectrum(view) -> tuple[np.ndarray, np.ndarray]:
    """Radially averaged amplitude spectrum of a square grey image.

    Returns ``(freqs, amplitude)``: ``freqs`` the integer radial frequencies 1 ... N//2
    (cycles/image; N//2 is the Nyquist radius), ``amplitude`` the mean |FFT| of the mean-subtracted,
    2-D Hann-windowed image over the frequencies (fx, fy) with round(sqrt(fx² + fy²)) = f
    (arbitrary units: grey levels times pixels).
    """
    a = _grey(view)
    n = a.shape[0]
    w = np.hanning(n + 2)[1:-1]   # no zero ends: every pixel counts
    amp = np.abs(np.fft.fft2((a - a.mean()) * np.outer(w, w)))
    f = np.fft.fftfreq(n) * n                     # cycles/image along each axis
    r = np.rint(np.hypot(*np.meshgrid(f, f, indexing="ij"))).astype(int)
    freqs = np.arange(1, n // 2 + 1)
    total = np.bincount(r.ravel(), amp.ravel(), minlength=n)
    count = np.bincount(r.ravel(), minlength=n)
    return freqs.astype(float), total[freqs] / count[freqs]


def amplitude_slope(view) -> float:
    """Slope of the amplitude spectrum in log-log coordinates (dimensionless).

    Method: the grey image as float, minus its mean, times a 2-D Hann window (the outer product
    of two 1-D windows, without their zero end points); the magnitude of its FFT, averaged over
    integer radial-frequency bins from 1 cycle/image up to the Nyquist radius N//2
    (:func:`spectrum`); the least-squares line of log10(amplitude) against log10(frequency) over
    the bins with amplitude > 0. Natural scenes give about -1 (amplitude ∝ 1/f), white noise 0;
    blur makes it steeper. NaN for a constant image (no bin above 0).
    """
    freqs, amp = spectrum(view)
    ok = amp > 1e-9 * max(float(amp.max()), 1e-300)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log10(freqs[ok]), np.log10(amp[ok]), 1)[0])


def rms_contrast(view) -> float:
    """RMS contrast: std / mean of the grey levels (dimensionless); 0 for an all-black image."""
    a = np.asarray(view)
    if a.ndim != 2 or a.size == 0:
        raise fail("view.shape", a.shape, "a 2-D grey image (H, W) with H, W >= 1")
    a = a.astype(float)
    if not np.isfinite(a).all() or a.min() < 0:
        raise fail("view", f"an image with values in [{a.min()}, {a.max()}]",
                    "finite grey levels >= 0", as_typed=True)
    mean = a.mean()
    return 0.0 if mean == 0 else float(a.std() / mean)


def rms_difference(a, b) -> float:
    """RMS difference of two images of the same shape (grey levels)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return float(np.sqrt(np.mean(d * d)))


# ---- image-difference functions ----------------------------------------------------------------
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


def half_width(angles_deg, curve, reference_deg: float = 90.0) -> float:
    """RIDF half-width (degrees): the smallest turn |a| at which the RIDF, averaged over the two
    directions (±a, over the angles given), first reaches half its value at ``reference_deg``;
    linear interpolation between the sampled turns. NaN if the curve never gets there or has no
    value at ``reference_deg``."""
    a, v = np.abs(np.asarray(angles_deg, float)), np.asarray(curve, float)
    turns = np.unique(a)
    sym = np.array([np.nanmean(v[a == t]) for t in turns])
    at = np.isclose(turns, reference_deg)
    if not at.any() or not np.isfinite(sym[at][0]) or sym[at][0] <= 0:
        return math.nan
    half = sym[at][0] / 2
    for i in range(1, len(turns)):
        if sym[i] >= half:
            t0, t1, v0, v1 = turns[i - 1], turns[i], sym[i - 1], sym[i]
            return float(t0 + (half - v0) / (v1 - v0) * (t1 - t0)) if v1 > v0 else float(t1)
    return math.nan


def at_distance(offsets_m, curve, d: float) -> float:
    """A TIDF at |offset| = ``d`` (m): the mean of its finite values at +d and -d
    (grey levels); NaN if neither was sampled or free."""
    o, v = np.asarray(offsets_m, float), np.asarray(curve, float)
    pick = np.isclose(np.abs(o), d) & np.isfinite(v)
    return float(v[pick].mean()) if pick.any() else math.nan


# ---- view sets ---------------------------------------------------------------------------------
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


def _crops(img: np.ndarray, tiles: int) -> list[np.ndarray]:
    """Non-overlapping square crops: side min(H, W) // tiles, centred, a tiles x k grid."""
    h, w = img.shape[:2]
    side = min(h, w) // tiles
    ny, nx = h // side, w // side
    y0, x0 = (h - ny * side) // 2, (w - nx * side) // 2
    return [img[y0 + i * side:y0 + (i + 1) * side, x0 + j * side:x0 + (j + 1) * side]
            for i in range(ny) for j in range(nx)]


def reference_photos(vision, render_size: int = 48, tiles: int = 1,
                     names=SCENES) -> dict[str, np.ndarray]:
    """Views of natural photographs shipped in scikit-image's wheel, measured like renders.

    Each photo (RGB; a grey one copied into the three channels) is cut into non-overlapping
    square crops of side min(H, W) // ``tiles`` (centred grid), each crop resized to
    ``render_size`` x ``render_size`` with ``cv2.INTER_AREA`` (the camera's render size, 48 by
    default) and passed through ``vision.process`` as if it were a render. Returns
    {photo name: (n_crops, size, size) uint8 views}. Only photos whose file lies in scikit-image's
    data folder are read (nothing is downloaded); the others are left out.
    """
    import skimage.data

    if int(tiles) != tiles or tiles < 1:
        raise fail("tiles", tiles, "a positive integer")
    vision.check_render_size(render_size)
    folder = Path(skimage.data.__file__).parent
    out = {}
    for name in PHOTOS if names is None else names:  # None: every photo, surfaces too
        if name not in PHOTOS:
            raise fail("photo", name, f"one of {sorted(PHOTOS)}")
        loader, file = PHOTOS[name]
        if not (folder / file).is_file():
            continue
        img = getattr(skimage.data, loader)()
        img = img[0] if isinstance(img, tuple) else img            # stereo pair: left image
        img = np.repeat(img[:, :, None], 3, axis=2) if img.ndim == 2 else img[:, :, :3]
        img = np.ascontiguousarray(img, np.uint8)
        out[name] = np.array([vision.process(cv2.resize(c, (render_size, render_size),
                                                        interpolation=cv2.INTER_AREA))
                              for c in _crops(img, int(tiles))], np.uint8)
    return out


# ---- summaries ---------------------------------------------------------------------------------
def unblurred(vision):
    """The same pipeline as ``vision`` without the box blur (``blur=1``): resize and grey only."""
    return type(vision)(**{**vision.settings(), "blur": 1})


def view_stats(views) -> dict:
    """Slope and contrast of a set of (N, n, n) views: mean and sd over the views (sd with
    ddof=0) and the per-view values."""
    views = np.asarray(views)
    if views.ndim != 3 or len(views) == 0:
        raise fail("views.shape", views.shape, "(N, n, n) with N >= 1")
    slopes = np.array([amplitude_slope(v) for v in views])
    contrast = np.array([rms_contrast(v) for v in views])
    return {"n_views": len(views), "slopes": slopes, "contrasts": contrast,
            "slope_mean": float(np.nanmean(slopes)), "slope_sd": float(np.nanstd(slopes)),
            "contrast_mean": float(contrast.mean()), "contrast_sd": float(contrast.std())}


def mean_spectrum(views) -> dict:
    """{"spectrum_freqs": (F,) cycles/image, "spectrum_mean": (F,) mean of the views'
    :func:`spectrum` amplitudes}."""
    spectra = [spectrum(v) for v in views]
    return {"spectrum_freqs": spectra[0][0], "spectrum_mean": np.mean([a for _, a in spectra], 0)}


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
    ``poses`` (N, 3), the :func:`view_stats` keys (``slope_mean``, ``slope_sd``,
    ``contrast_mean``, ...), ``angles_deg``, ``ridf`` (N, A) and ``ridf_mean`` (A,), ``offsets_m``,
    ``tidf`` (N, D) and ``tidf_mean`` (D,, NaN-skipping mean over the poses), ``spectrum_freqs``
    and ``spectrum_mean`` (:func:`mean_spectrum` of the views); the same views without the blur
    (:func:`unblurred`, rendered at the same poses): ``views_unblurred``,
    ``slope_mean_unblurred``, ``slope_sd_unblurred``, ``spectrum_mean_unblurred``; and the numbers
    ``ridf_half_width_deg`` (:func:`half_width` of ``ridf_mean``, against the turn of 90°),
    ``ridf_90`` (grey levels), ``tidf_0.1`` and ``tidf_0.5`` (:func:`at_distance` of ``tidf_mean``,
    grey levels).
    """
    from mbnav.fitness.routes import resolve_route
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
