"""Rotational-familiarity and on-route steering scores of the fitness check.

``familiarity_scores`` gives (rf_error_deg, rf_depth) of novelty curves, ``signal_score`` the
fraction of restoring steering signals s = (d_L − d_R)/(d_L + d_R), ``signal_slope`` the slope
ds/dδ near δ = 0, and ``turn_gain`` the ratio Σ p·n / Σ n² of the ω the law commands on the
training path (``route_steering``) to the ω the route needs. Poses for the diagnostic lie between
stored views (``between_snapshots``), ``snapshot_interval`` apart (the app's
``trial.snapshot_interval``). Definitions: the ``mbnav.fitness`` package docstring.
"""

from __future__ import annotations

import math

import numpy as np


def familiarity_scores(offsets_deg, novelty) -> tuple[float, float]:
    """(rf_error_deg, rf_depth) of novelty curves (P, O) over offsets_deg (O,); see module doc."""
    off = np.asarray(offsets_deg, float)
    nov = np.atleast_2d(np.asarray(novelty, float))
    err = np.abs(off[np.argmin(nov, axis=1)])
    far = np.abs(off) >= 45
    zero = nov[:, int(np.argmin(np.abs(off)))]
    if not far.any():
        return float(np.median(err)), math.nan
    mfar = nov[:, far].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(mfar > 0, (mfar - zero) / mfar, np.nan)
    ok = np.isfinite(depth)
    return float(np.median(err)), float(np.median(depth[ok])) if ok.any() else math.nan


def signal_score(offsets_deg, signal, max_offset: float = 45.0) -> float:
    """Fraction of (pose, offset) with 0 < |offset| ≤ max_offset where the steering signal
    s = (d_L − d_R)/(d_L + d_R) has the sign of the offset, i.e. steers back toward the route
    heading (1 = always restoring, 0.5 = chance, 0 = always away)."""
    off = np.asarray(offsets_deg, float)
    sig = np.atleast_2d(np.asarray(signal, float))
    m = (off != 0) & (np.abs(off) <= max_offset)
    if not m.any():
        return math.nan
    return float((np.sign(sig[:, m]) == np.sign(off[m])).mean())


def signal_slope(offsets_deg, signal, max_offset: float = 20.0) -> float:
    """Median over poses of the least-squares slope (per radian) of the steering signal
    s(δ) = (d_L − d_R)/(d_L + d_R) for |δ| ≤ max_offset, through the origin.

    With ω = −α·s ≈ −α·slope·δ the heading error decays at rate α·slope, and on a turn of radius R
    at speed v the robot lags the route heading by about δ ≈ v / (R·α·slope) rad: a slope ≥ 1
    keeps that lag under ~17° at v_test ≈ 0.17 m/s and R = 0.55 m at α = 1 rad/s."""
    off = np.radians(np.asarray(offsets_deg, float))
    sig = np.atleast_2d(np.asarray(signal, float))
    m = np.abs(off) <= np.radians(max_offset) + 1e-9
    if (off[m] != 0).sum() == 0:
        return math.nan
    x = off[m]
    return float(np.median(sig[:, m] @ x / (x @ x)))


def pose_indices(n_snapshots: int, n: int) -> np.ndarray:
    """``n`` snapshot indices spread over the route's interior (not its first/last view)."""
    return np.unique(np.linspace(0, n_snapshots - 1, n + 2).round().astype(int)[1:-1])


def between_snapshots(training, n: int, control_dt: float,
                      snapshot_interval: float) -> np.ndarray:
    """``n`` poses (n, 3) of the training path between two stored views (0.2 s after one, at the
    paper's 0.5 s interval), so that the diagnostic tests generalisation (novelty at offset 0 is
    not trivially zero)."""
    every = int(round(snapshot_interval / control_dt))
    idx = pose_indices(len(training.snapshot_poses) - 1, n) * every + every // 2
    path = np.asarray(training.path)
    return path[np.clip(idx, 0, len(path) - 1), 1:4]


def route_steering(model, sim, training, vision, alpha: float, v_ratio: float,
                   snapshot_interval: float) -> dict:
    """The steering law evaluated *on* the training path, heading exact, between views.

    Returns arrays t, ``predicted`` = ω the law would command there (−α·s at offset 0, s the
    signal), and ``needed`` = the training yaw rate × v_test / v_train (the ω that retraces the
    route's geometry at the test speed). Where the two differ the robot drifts off the route.
    """
    from mbnav.nav.familiarity import rotational_familiarity

    path = np.asarray(training.path)
    every = int(round(snapshot_interval / sim.control_dt))
    idx = np.arange(len(training.snapshot_poses) - 1) * every + every // 2
    idx = idx[(idx >= 1) & (idx < len(path) - 1)]
    th = np.unwrap(path[:, 3])
    needed = (th[idx + 1] - th[idx - 1]) / (path[idx + 1, 0] - path[idx - 1, 0]) * v_ratio
    out = rotational_familiarity(model, sim, training, path[idx, 1:4], [0.0], vision)
    return {"t": path[idx, 0], "predicted": -alpha * np.asarray(out["signal"])[:, 0],
            "needed": needed}


def turn_gain(needed, predicted, min_rate: float = 0.05) -> float:
    """Least-squares ratio Σ p·n / Σ n² over the turning parts (|n| ≥ min_rate rad/s): 1 = the
    law alone turns as the route does; < 1 under-turns (the robot must lag to turn); nan if the
    route has no turn."""
    n, p = np.asarray(needed, float), np.asarray(predicted, float)
    m = np.abs(n) >= min_rate
    return float(p[m] @ n[m] / (n[m] @ n[m])) if m.any() else math.nan
