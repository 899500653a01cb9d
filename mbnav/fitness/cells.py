"""World fitness check: is a world fit for visual route following, across seeds, routes and metrics?

For every world seed × route the check trains once along the route and then runs, from the same
noisy start poses (trial t uses the same start-pose noise under every controller):

============================  ==========================================================  ======
controller                    model                                                       target
============================  ==========================================================  ======
``pm_euclidean``              perfect memory, stored views, Euclidean distance            ≥ 95 %
``pm_l1``                     perfect memory, L1 distance                                 (none)
``pm_cosine``                 perfect memory, cosine distance 1 − x·m / (|x||m|)          ≥ 90 %
``blind``                     perfect memory, Euclidean, steering gain α = 0              ≤ 10 %
``flyhash``                   FlyHash κ = 0.5, N_KC = 16000, stored hashes, Hamming       ≥ 80 %
============================  ==========================================================  ======

FlyHash trials also differ in the random PN→KC matrix W (seed = trial). The rotational-familiarity
diagnostic rotates the camera in place at a few poses of the training path between two
stored views (so the minimum is not trivially a stored view) and records the novelty of the
*middle* field and the steering signal for each model. A world is fit when the novelty has one
clear minimum at offset 0 under every metric. Four numbers summarise it per model:

* ``rf_error_deg`` — median over poses of |argmin_offset novelty(offset)| (0 is ideal);
* ``rf_depth`` — median over poses of (mean novelty over |offset| ≥ 45° − novelty(0)) / mean
  novelty over |offset| ≥ 45° (1 = a deep, sharp minimum; ≤ 0 = no minimum at the route heading).
* ``rf_restoring`` — fraction of (pose, 0 < |offset| ≤ 45°) where the steering signal
  (d_L − d_R)/(d_L + d_R) turns the robot back toward the route heading (1 ideal, 0.5 chance).
* ``rf_slope`` — median slope (per rad) of that signal for |offset| ≤ 20°: how hard the law
  steers back (see ``signal_slope``; a small slope makes the robot overshoot turns).

``turn_gain`` evaluates the law along the whole training path (heading exact, between
views): the least-squares ratio of the ω it commands there to the ω that retraces the route at
the test speed, over the turning parts (``route_steering``, ``turn_gain``). Near 1 the law turns
where the route turns; well below 1 the robot must lag behind the route heading to turn at all,
which in a doorway means touching a jamb. The figure ``steering_s<seed>_<route>.png`` plots
both along the route.

Per cell and controller the tables also give the median ``coverage`` (fraction of the route
followed while within 0.5 m of it), the fraction of trials that ``collided`` with anything
(a trial runs for the route length, so a robot that reached the end may still bump into
something there) and the bodies most often touched first (``first_contacts``).

``success_rate`` uses ``success_radius`` (default 2 m, the experiment's); ``within_1m`` is the
stricter fraction of final distances under 1 m.

Routes: scripted ``mbnav.nav.ROUTES`` names, planned ``mbnav.nav.planner.WAYPOINT_ROUTES`` names
(default second route: the scripted ``dining_sofa``), or waypoints ``"x,y;x,y;..."`` planned
on each world.

Command (quick look: ``--trials 3 --world-seeds 0 1``; a 30 s trial takes ~3 s per worker)::

    python -m mbnav.fitness --world-seeds 0 1 2 3 4 --routes paper dining_sofa \
        --trials 10 --out DIR

prints the grid (successes and median final distance per seed × route × controller) and the
per-controller table, and writes into DIR ``cells.csv`` (one row per seed × route × controller),
``trials.csv``, ``summary.csv``, ``summary.md`` and, per seed × route, the figures
``views_s<seed>_<route>.png`` (renders and 33×33 views along the route),
``familiarity_s<seed>_<route>.png`` (novelty and steering signal vs heading, per metric) and
``trajectories_s<seed>_<route>.png`` (every trial on the map, per controller) and
``steering_s<seed>_<route>.png`` (on-route ω commanded vs needed, per model).
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pandas as pd

METRICS = ("euclidean", "l1", "cosine")
CONTROLLERS = ("pm_euclidean", "pm_l1", "pm_cosine", "blind", "flyhash")
TARGETS = {"pm_euclidean": (">=", 0.95), "pm_cosine": (">=", 0.90), "blind": ("<=", 0.10),
           "flyhash": (">=", 0.80)}
CELL_COLUMNS = ["world_seed", "route", "controller", "trials", "successes", "success_rate",
                "median_final_distance", "median_mean_deviation", "median_coverage", "collisions",
                "within_1m", "first_contacts", "rf_error_deg", "rf_depth", "rf_restoring",
                "rf_slope", "turn_gain", "route_length", "seconds"]
OFFSETS_DEG = tuple(range(-90, 91, 5))
SNAPSHOT_INTERVAL = 0.5  # s between stored views (the paper's)
# start-pose noise of the trials (mbnav.nav.Noise fields), as conf/config.yaml: 5 cm and 2°
DEFAULT_NOISE = {"start_pose": 0.05, "start_heading": math.radians(2.0)}


# ------------------------------------------------------------------ routes and models
def resolve_route(spec, world, speed: float | None = None):
    """A Route from a name in ``mbnav.nav.ROUTES``, a Route object, or waypoints planned on
    ``world`` by ``plan_route`` at ``speed`` (default the paper's v_train): a name in
    ``mbnav.nav.planner.WAYPOINT_ROUTES``, ``"x,y;x,y;..."`` or a list of (x, y)."""
    from mbnav.nav.planner import WAYPOINT_ROUTES, plan_route
    from mbnav.nav.route import ROUTES, V_TRAIN, Route, get_route

    v = V_TRAIN if speed is None else speed
    if isinstance(spec, Route):
        return spec
    if isinstance(spec, str) and spec in WAYPOINT_ROUTES and spec not in ROUTES:
        return plan_route(world, WAYPOINT_ROUTES[spec], speed=v, name=spec)
    if isinstance(spec, str) and ";" not in spec:
        if spec not in ROUTES:
            raise ValueError(f"route={spec!r} is invalid: must be one of {sorted(ROUTES)} "
                             f"(scripted), {sorted(WAYPOINT_ROUTES)} (planned) or 'x,y;x,y;...'")
        return get_route(spec)
    pts = spec
    if isinstance(spec, str):
        try:
            pts = [tuple(float(c) for c in p.split(",")) for p in spec.split(";") if p.strip()]
        except ValueError:
            raise ValueError(f"route={spec!r} is invalid: must be a route name or "
                             "'x,y;x,y;...' waypoints") from None
    return plan_route(world, pts, speed=v, name=route_label(spec))


def route_label(spec) -> str:
    """Short name of a route spec for tables and file names."""
    if hasattr(spec, "name"):
        return str(spec.name)
    if isinstance(spec, str) and ";" not in spec:
        return spec
    pts = spec if not isinstance(spec, str) else spec.split(";")
    return f"planned{len(pts)}"


def perfect_memory(views, metric: str):
    """Perfect memory (the pixels themselves) storing ``views`` (N, n_pn), compared by metric."""
    from mbnav.models import MushroomBody, PerfectMemory, StoredMemory

    x = _as_tensor(views)
    mb = MushroomBody(PerfectMemory(x.shape[1]), StoredMemory(metric=metric))
    mb.learn(x)
    return mb


def flyhash(views, n_kc: int, kappa: float, seed: int):
    """FlyHash (W seeded by ``seed``) with stored hashes and Hamming distance, storing ``views``."""
    from mbnav.models import FlyHash, MushroomBody, StoredMemory

    x = _as_tensor(views)
    mb = MushroomBody(FlyHash(x.shape[1], n_kc, kappa=kappa, seed=seed),
                      StoredMemory(metric="hamming"))
    mb.learn(x)
    return mb


def _as_tensor(views):
    import torch

    return torch.as_tensor(np.asarray(views))


# ------------------------------------------------------------------ one world seed × route
def _trial_rows(job, sim, training, vision, pms, v_test: float) -> tuple[list, dict]:
    """All controllers × trials of one cell; trial t shares its start-pose noise across them.
    Returns the summary rows and, per controller, the (T, 2) paths of its trials."""
    from mbnav.nav.trial import Noise, run_trial

    ctrls = job["controllers"]
    rows, paths = [], {c: [] for c in ctrls}
    for t in range(job["trials"]):
        fh = (flyhash(training.views, job["n_kc"], job["kappa"], seed=t)
              if "flyhash" in ctrls else None)
        for ctrl in ctrls:
            model = fh if ctrl == "flyhash" else pms["pm_euclidean" if ctrl == "blind" else ctrl]
            rng = np.random.default_rng([job["seed"], job["world_seed"], t])
            res = run_trial(sim, model, training, vision=vision, v_test=v_test,
                            alpha=0.0 if ctrl == "blind" else job["alpha"],
                            duration=job["duration"], success_radius=job["success_radius"],
                            noise=Noise(**job["noise"]), rng=rng)
            hit = res.collisions[0] if res.collisions else (math.nan, "")
            rows.append({"world_seed": job["world_seed"], "route": job["label"],
                         "controller": ctrl, "trial": t, **res.summary(),
                         "first_contact": hit[1], "first_contact_t": hit[0]})
            paths[ctrl].append(np.stack([res.x, res.y], axis=1).astype(np.float32))
    return rows, paths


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
    keeps that lag under ~17° for the paper's v_test ≈ 0.17 m/s and R = 0.55 m at α = 1."""
    off = np.radians(np.asarray(offsets_deg, float))
    sig = np.atleast_2d(np.asarray(signal, float))
    m = np.abs(off) <= np.radians(max_offset) + 1e-9
    if (off[m] != 0).sum() == 0:
        return math.nan
    x = off[m]
    return float(np.median(sig[:, m] @ x / (x @ x)))


def _pose_indices(n_snapshots: int, n: int) -> np.ndarray:
    """``n`` snapshot indices spread over the route's interior (not its first/last view)."""
    return np.unique(np.linspace(0, n_snapshots - 1, n + 2).round().astype(int)[1:-1])


def between_snapshots(training, n: int, control_dt: float) -> np.ndarray:
    """``n`` poses (n, 3) of the training path between two stored views (0.2 s after one), so that
    the diagnostic tests generalisation (novelty at offset 0 is not trivially zero)."""
    every = int(round(SNAPSHOT_INTERVAL / control_dt))
    idx = _pose_indices(len(training.snapshot_poses) - 1, n) * every + every // 2
    path = np.asarray(training.path)
    return path[np.clip(idx, 0, len(path) - 1), 1:4]


def route_steering(model, sim, training, vision, alpha: float, v_ratio: float) -> dict:
    """The steering law evaluated *on* the training path, heading exact, between views.

    Returns arrays t, ``predicted`` = ω the law would command there (−α·s at offset 0, s the
    signal), and ``needed`` = the training yaw rate × v_test / v_train (the ω that retraces the
    route's geometry at the test speed). Where the two differ the robot drifts off the route.
    """
    from mbnav.nav.familiarity import rotational_familiarity

    path = np.asarray(training.path)
    every = int(round(SNAPSHOT_INTERVAL / sim.control_dt))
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


def _familiarity(job, sim, training, vision, models) -> dict:
    """Rotational-familiarity curves (P, O) of every model at a few snapshot poses."""
    if job["familiarity_poses"] == 0:
        return {"poses": np.zeros((0, 3)), "offsets_deg": np.asarray(job["offsets_deg"], float),
                "curves": {}, "signals": {}, "steering": {}}
    from mbnav.nav.familiarity import rotational_familiarity

    poses = between_snapshots(training, job["familiarity_poses"], sim.control_dt)
    curves, signals, steering = {}, {}, {}
    for name, model in models.items():
        out = rotational_familiarity(model, sim, training, poses, job["offsets_deg"], vision)
        curves[name] = np.asarray(out["novelty"], float)
        signals[name] = np.asarray(out["signal"], float)
        steering[name] = route_steering(model, sim, training, vision, job["alpha"],
                                        job["v_ratio"])
    return {"poses": poses, "offsets_deg": np.asarray(job["offsets_deg"], float),
            "curves": curves, "signals": signals, "steering": steering}


def run_cell(job: dict) -> dict:
    """Train along one route in one world seed, run every controller's trials, and diagnose.

    ``job`` holds the fields ``fitness`` fills in (world, world_seed, route, trials, ...).
    Returns trial rows, familiarity curves, views along the route and the training path.
    """
    import torch

    from mbnav.nav.training import train
    from mbnav.nav.vision import Vision
    from mbnav.sim import Simulation

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    with Simulation(job["world_seed"], world=job["world"]) as sim:
        route = resolve_route(job["route"], sim.world, job["v_train"])
        vision = Vision()
        training = train(sim, route, vision, snapshot_interval=SNAPSHOT_INTERVAL)
        pms = {f"pm_{m}": perfect_memory(training.views, m) for m in METRICS}
        v_train = max(abs(c[0]) for c in route.commands)
        v_test = job["v_test"] or 0.4 * v_train
        job = {**job, "v_ratio": v_test / v_train}
        rows, paths = _trial_rows(job, sim, training, vision, pms, v_test)
        models = dict(pms)
        if "flyhash" in job["controllers"]:
            models["flyhash"] = flyhash(training.views, job["n_kc"], job["kappa"], seed=0)
        fam = _familiarity(job, sim, training, vision, models)
        idx = _pose_indices(len(training.snapshot_poses), job["n_views"])
        poses = np.asarray(training.snapshot_poses)[idx]
        rgb = [sim.render_at(*map(float, p)) for p in poses]
        world = sim.world.to_dict()
    return {"job": job, "trials": rows, "paths": paths, "familiarity": fam, "view_poses": poses,
            "rgb": rgb,
            "grey": [vision.process(im) for im in rgb], "path": np.asarray(training.path),
            "route_length": float(training.length), "world": world,
            "seconds": time.perf_counter() - t0}


# ------------------------------------------------------------------ tables
def cell_table(results: list[dict]) -> pd.DataFrame:
    """One row per world seed × route × controller (CELL_COLUMNS)."""
    rows = []
    for res in results:
        df = pd.DataFrame(res["trials"])
        fam = res["familiarity"]
        for ctrl in res["job"]["controllers"]:
            d = df[df.controller == ctrl]
            key = "pm_euclidean" if ctrl == "blind" else ctrl
            curve, sig = fam["curves"].get(key), fam["signals"].get(key)
            err, depth = ((math.nan, math.nan) if curve is None
                          else familiarity_scores(fam["offsets_deg"], curve))
            restoring = math.nan if sig is None else signal_score(fam["offsets_deg"], sig)
            slope = math.nan if sig is None else signal_slope(fam["offsets_deg"], sig)
            st = fam["steering"].get(key)
            gain = math.nan if st is None else turn_gain(st["needed"], st["predicted"])
            rows.append({
                "world_seed": res["job"]["world_seed"], "route": res["job"]["label"],
                "controller": ctrl, "trials": len(d), "successes": int(d.success.sum()),
                "success_rate": float(d.success.mean()),
                "median_final_distance": float(d.final_distance.median()),
                "median_mean_deviation": float(d.mean_deviation.median()),
                "median_coverage": float(d.coverage.median()),
                "collisions": int((d.n_collisions > 0).sum()),
                "first_contacts": _count_names(d.first_contact),
                "within_1m": float((d.final_distance < 1.0).mean()),
                "rf_error_deg": err, "rf_depth": depth, "rf_restoring": restoring,
                "rf_slope": slope, "turn_gain": gain,
                "route_length": res["route_length"], "seconds": res["seconds"]})
    return pd.DataFrame(rows, columns=CELL_COLUMNS)


def _count_names(names, top: int = 3) -> str:
    """'a×5, b×2' for the ``top`` most frequent non-empty names (ties by name)."""
    vc = pd.Series([n for n in names if isinstance(n, str) and n]).value_counts()
    items = sorted(vc.items(), key=lambda kv: (-kv[1], kv[0]))[:top]
    return ", ".join(f"{k}×{v}" for k, v in items)


def _merge_counts(strings, top: int = 3) -> str:
    """Merge several ``_count_names`` strings into one."""
    total: dict[str, int] = {}
    for s in strings:
        for item in filter(None, str(s).split(", ")) if isinstance(s, str) else []:
            name, n = item.rsplit("×", 1)
            total[name] = total.get(name, 0) + int(n)
    items = sorted(total.items(), key=lambda kv: (-kv[1], kv[0]))[:top]
    return ", ".join(f"{k}×{v}" for k, v in items)


def summary_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Per controller over all cells: success rate, its 95 % Wilson interval, medians, target."""
    from mbnav.analysis import wilson_interval

    rows = []
    for ctrl in cells.controller.unique():
        d = cells[cells.controller == ctrl]
        n, k = int(d.trials.sum()), int(d.successes.sum())
        lo, hi = wilson_interval(k, n) if n else (math.nan, math.nan)
        op, thr = TARGETS.get(ctrl, (None, None))
        rate = k / n if n else math.nan
        ok = None if op is None else (rate >= thr if op == ">=" else rate <= thr)
        rows.append({"controller": ctrl, "trials": n, "successes": k, "success_rate": rate,
                     "ci_low": lo, "ci_high": hi,
                     "median_final_distance": float(d.median_final_distance.median()),
                     "median_coverage": float(d.median_coverage.median()),
                     "collided": float(d.collisions.sum() / n) if n else math.nan,
                     "first_contacts": _merge_counts(d.first_contacts),
                     "cells_all_success": int((d.success_rate == 1).sum()), "cells": len(d),
                     "rf_error_deg": float(d.rf_error_deg.median()),
                     "rf_depth": float(d.rf_depth.median()),
                     "rf_restoring": float(d.rf_restoring.median()),
                     "rf_slope": float(d.rf_slope.median()),
                     "turn_gain": float(d.turn_gain.median()),
                     "within_1m": float((d.within_1m * d.trials).sum() / n) if n else math.nan,
                     "target": "" if op is None else f"{op} {thr:.0%}",
                     "meets_target": "" if ok is None else ("yes" if ok else "NO")})
    return pd.DataFrame(rows)


def format_summary(summary: pd.DataFrame) -> str:
    """Markdown table of ``summary_table``."""
    head = ("| controller | success | 95% CI | < 1 m | median final dist (m) | coverage | "
            "collided | cells 100% | rf error (deg) | rf depth | rf restoring | rf slope | "
            "turn gain | target | pass | first contacts |")
    lines = [head, "|" + "---|" * 16]
    for r in summary.itertuples():
        lines.append(f"| {r.controller} | {r.successes}/{r.trials} = {r.success_rate:.0%} | "
                     f"{r.ci_low:.0%}–{r.ci_high:.0%} | {r.within_1m:.0%} | "
                     f"{r.median_final_distance:.2f} | {r.median_coverage:.2f} | "
                     f"{r.collided:.0%} | {r.cells_all_success}/{r.cells} | "
                     f"{r.rf_error_deg:.0f} | {r.rf_depth:.2f} | {r.rf_restoring:.2f} | "
                     f"{r.rf_slope:.2f} | {r.turn_gain:.2f} | "
                     f"{r.target} | {r.meets_target} | {r.first_contacts} |")
    return "\n".join(lines)


def format_cells(cells: pd.DataFrame) -> str:
    """Markdown grid: success rate (median final distance) per world seed × route × controller."""
    ctrls = list(cells.controller.unique())
    lines = ["| seed | route | " + " | ".join(ctrls) + " |", "|" + "---|" * (2 + len(ctrls))]
    for (seed, route), d in cells.groupby(["world_seed", "route"], sort=False):
        by = d.set_index("controller")
        vals = [f"{by.successes[c]}/{by.trials[c]} ({by.median_final_distance[c]:.2f} m)"
                for c in ctrls]
        lines.append(f"| {seed} | {route} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


# ------------------------------------------------------------------ figures
def plot_views(res: dict):
    """Image strip: camera renders (top) and processed 33×33 views (bottom) along the route."""
    from matplotlib.figure import Figure

    n = len(res["rgb"])
    fig = Figure(figsize=(1.6 * n, 3.6))
    axes = fig.subplots(2, n, squeeze=False)
    for k in range(n):
        x, y, th = res["view_poses"][k]
        axes[0, k].imshow(res["rgb"][k])
        axes[0, k].set_title(f"({x:.1f}, {y:.1f}) {np.degrees(th):.0f}°", fontsize=7)
        axes[1, k].imshow(res["grey"][k], cmap="gray", vmin=0, vmax=255)
        for c in (4.5, 10.5, 21.5, 26.5):  # field edges: left 0-21, middle 5-26, right 11-32
            axes[1, k].axvline(c, color="tab:red", lw=0.4, alpha=0.6)
        for a in axes[:, k]:
            a.set_xticks([])
            a.set_yticks([])
    job = res["job"]
    fig.suptitle(f"views along route {job['label']}, world seed {job['world_seed']}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_trajectories(res: dict):
    """Top-down map per controller: training path (black) and trial paths (green: success)."""
    from matplotlib.figure import Figure

    from mbnav.analysis import draw_world

    job = res["job"]
    df = pd.DataFrame(res["trials"])
    ctrls = job["controllers"]
    fig = Figure(figsize=(3.0 * len(ctrls), 3.8))
    axes = fig.subplots(1, len(ctrls), squeeze=False)[0]
    world = {**res["world"], "start": res["path"][0, 1:3].tolist(),
             "end": res["path"][-1, 1:3].tolist()}
    for ax, ctrl in zip(axes, ctrls, strict=True):
        draw_world(ax, world, success_radius=job["success_radius"])
        ax.plot(res["path"][:, 1], res["path"][:, 2], color="k", lw=1.5)
        ok = df[df.controller == ctrl].success.tolist()
        for xy, good in zip(res["paths"][ctrl], ok, strict=True):
            ax.plot(xy[:, 0], xy[:, 1], color="tab:green" if good else "tab:red", lw=0.8)
        ax.set_title(f"{ctrl}: {sum(ok)}/{len(ok)}", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("")
        ax.set_ylabel("")
    fig.suptitle(f"trials, route {job['label']}, world seed {job['world_seed']}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_familiarity(res: dict):
    """Rotational familiarity per pose (columns): novelty / max (top) and steering signal
    (d_L − d_R)/(d_L + d_R) (bottom) vs heading offset, one line per model."""
    from matplotlib.figure import Figure

    fam = res["familiarity"]
    n = len(fam["poses"])
    fig = Figure(figsize=(3.2 * n, 5.2))
    axes = fig.subplots(2, n, squeeze=False, sharex=True)
    off = fam["offsets_deg"]
    for k in range(n):
        for name, curves in fam["curves"].items():
            c = curves[k]
            axes[0, k].plot(off, c / max(float(np.max(c)), 1e-12), label=name, lw=1)
            axes[1, k].plot(off, fam["signals"][name][k], label=name, lw=1)
        x, y, th = fam["poses"][k]
        axes[0, k].set_title(f"pose ({x:.1f}, {y:.1f}, {np.degrees(th):.0f}°)", fontsize=8)
        axes[1, k].set_xlabel("heading offset (deg)")
        for a in axes[:, k]:
            a.axvline(0, color="k", lw=0.5)
        axes[1, k].axhline(0, color="k", lw=0.5)
    axes[0, 0].set_ylabel("middle novelty / max")
    axes[1, 0].set_ylabel("signal (restoring: sign = offset)")
    axes[0, -1].legend(fontsize=6)
    job = res["job"]
    fig.suptitle(f"rotational familiarity, route {job['label']}, world seed {job['world_seed']}",
                 fontsize=9)
    fig.tight_layout()
    return fig


def plot_steering(res: dict):
    """On-route steering: ω the law commands on the training path vs the ω the route needs."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3.2))
    ax = fig.subplots()
    steer = res["familiarity"]["steering"]
    for k, (name, st) in enumerate(steer.items()):
        if k == 0:
            ax.plot(st["t"], st["needed"], color="k", lw=2, label="needed (training ω × v ratio)")
        ax.plot(st["t"], st["predicted"], lw=1, label=f"{name}: −α·s at offset 0")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set(xlabel="training time (s)", ylabel="ω (rad/s)")
    ax.legend(fontsize=6)
    job = res["job"]
    ax.set_title(f"on-route steering, route {job['label']}, world seed {job['world_seed']}",
                 fontsize=9)
    fig.tight_layout()
    return fig


def save_figures(results: list[dict], out: Path) -> list[Path]:
    paths = []
    for res in results:
        tag = f"s{res['job']['world_seed']}_{res['job']['label']}"
        for kind, fn in (("views", plot_views), ("familiarity", plot_familiarity),
                         ("trajectories", plot_trajectories), ("steering", plot_steering)):
            if kind in ("familiarity", "steering") and not len(res["familiarity"]["poses"]):
                continue
            path = out / f"{kind}_{tag}.png"
            fn(res).savefig(path, dpi=110)
            paths.append(path)
    return paths


# ------------------------------------------------------------------ the check
def fitness(world_seeds=(0, 1, 2, 3, 4), routes=("paper", "dining_sofa"), trials: int = 10,
            *,
            world: str = "apartment", v_train: float | None = None, v_test: float | None = None,
            alpha: float = 1.0, duration: float | None = None, success_radius: float = 2.0,
            noise: dict | None = None, n_kc: int = 16000, kappa: float = 0.5,
            familiarity_poses: int = 3, offsets_deg=OFFSETS_DEG, n_views: int = 8,
            workers: int = 2, seed: int = 0, out: str | Path | None = None,
            controllers=CONTROLLERS,
            verbose: bool = True) -> pd.DataFrame:
    """Run the fitness check; returns ``cell_table`` (one row per seed × route × controller).

    Args:
        world_seeds: world seeds to build.  routes: route names (``mbnav.nav.ROUTES``), Route
            objects, or waypoint specs ``"x,y;x,y;..."`` planned on each world by ``plan_route``.
        trials: trials per controller per cell (start-pose noise; FlyHash W seed = trial index).
        v_train: speed for planned routes (default: the paper route's).  v_test: test speed
            (default 0.4 × the route's training speed, as the paper's 0.2 / 0.5).
        alpha: steering gain (blind control: 0).  duration: trial length (None: run_trial's).
        success_radius: final distance (m) counted as success.  noise: ``Noise(**noise)``.
        n_kc, kappa: FlyHash size and sparsity.  workers: processes (1 runs inline; at most 2).
        out: folder for cells.csv, trials.csv, summary.csv/.md and figures (None: nothing written).
        controllers: a subset of CONTROLLERS to run (quick looks, e.g. pm_euclidean and blind).
    """
    if not (isinstance(trials, int) and trials >= 1):
        raise ValueError(f"trials={trials!r} is invalid: must be an integer >= 1")
    if not (isinstance(workers, int) and 1 <= workers <= 2):
        raise ValueError(f"workers={workers!r} is invalid: must be 1 or 2")
    if not list(world_seeds) or not list(routes):
        raise ValueError(f"world_seeds={world_seeds!r}, routes={routes!r} are invalid: "
                         "must both be non-empty")
    bad = [c for c in controllers if c not in CONTROLLERS]
    if bad or not list(controllers):
        raise ValueError(f"controllers={list(controllers)!r} is invalid: must be a non-empty "
                         f"subset of {list(CONTROLLERS)}")
    check_routes(routes, world, world_seeds, v_train)
    kw = dict(locals())
    jobs = [_job(ws, r, kw) for ws in world_seeds for r in routes]
    t0 = time.perf_counter()
    if workers == 1 or len(jobs) == 1:
        results = [run_cell(j) for j in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as ex:
            results = list(ex.map(run_cell, jobs))
    cells = cell_table(results)
    summary = summary_table(cells)
    if verbose:
        print(format_cells(cells), "\n", format_summary(summary), sep="\n")
        print(f"\n{len(jobs)} cells × {len(controllers)} controllers × {trials} trials in "
              f"{time.perf_counter() - t0:.0f} s ({workers} workers)")
    if out is not None:
        _write(Path(out), results, cells, summary)
    return cells


def check_routes(routes, world: str, world_seeds, v_train: float | None = None) -> None:
    """Resolve every route on every world seed's geometry (no PyBullet) so that a bad name or
    waypoint fails at once with its ValueError, before any worker starts."""
    from mbnav.sim import make_world

    for ws in world_seeds:
        w = make_world(world, int(ws))
        for r in routes:
            resolve_route(r, w, v_train)


def _job(world_seed, route, kw: dict) -> dict:
    """The picklable description of one cell for ``run_cell``."""
    job = {k: kw[k] for k in ("world", "trials", "v_train", "alpha", "duration", "success_radius",
                              "n_kc", "kappa", "familiarity_poses", "n_views", "seed")}
    job.update(world_seed=int(world_seed), route=route, label=route_label(route),
               offsets_deg=tuple(kw["offsets_deg"]), controllers=tuple(kw["controllers"]),
               noise=dict(DEFAULT_NOISE if kw["noise"] is None else kw["noise"]),
               v_test=kw["v_test"])
    return job


def _write(out: Path, results, cells, summary) -> None:
    out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([r for res in results for r in res["trials"]]).to_csv(out / "trials.csv",
                                                                      index=False)
    cells.to_csv(out / "cells.csv", index=False)
    summary.to_csv(out / "summary.csv", index=False)
    (out / "summary.md").write_text(format_cells(cells) + "\n\n" + format_summary(summary) + "\n")
    save_figures(results, out)


def main(argv=None) -> pd.DataFrame:
    ap = argparse.ArgumentParser(prog="python -m mbnav.fitness", description=__doc__.split("\n")[0])
    ap.add_argument("--world-seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--routes", nargs="+", default=["paper", "dining_sofa"],
                    help="scripted (mbnav.nav.ROUTES) or planned (mbnav.nav.planner."
                    "WAYPOINT_ROUTES) route names, or waypoints 'x,y;x,y;...'")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--world", default="apartment")
    ap.add_argument("--alpha", type=float, default=1.0)
    ap.add_argument("--v-test", type=float, default=None)
    ap.add_argument("--success-radius", type=float, default=2.0)
    ap.add_argument("--start-noise", type=float, nargs=2, default=[0.05, 2.0],
                    metavar=("METRES", "DEGREES"), help="start-pose sd: position, heading")
    ap.add_argument("--familiarity-poses", type=int, default=3, help="0 skips the diagnostic")
    ap.add_argument("--n-kc", type=int, default=16000)
    ap.add_argument("--kappa", type=float, default=0.5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="folder for tables and figures")
    a = ap.parse_args(argv)
    try:  # bad input gets one line; errors in the run itself keep their traceback
        if not 1 <= a.workers <= 2:
            raise ValueError(f"--workers={a.workers} is invalid: must be 1 or 2")
        check_routes(a.routes, a.world, a.world_seeds)
    except ValueError as e:
        ap.error(str(e))
    return fitness(a.world_seeds, a.routes, a.trials, world=a.world, alpha=a.alpha,
                   v_test=a.v_test, success_radius=a.success_radius, n_kc=a.n_kc,
                   kappa=a.kappa, workers=a.workers, seed=a.seed, out=a.out,
                   familiarity_poses=a.familiarity_poses, controllers=a.controllers,
                   noise={"start_pose": a.start_noise[0],
                          "start_heading": math.radians(a.start_noise[1])})


if __name__ == "__main__":
    main()
