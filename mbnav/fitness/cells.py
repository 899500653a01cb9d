"""One cell of the fitness check (world seed × route): train along the route, run every
controller's trials from shared noisy start poses, and record the rotational-familiarity
diagnostic. ``run_cell`` is the worker function (picklable by module path for a spawn pool).

Torch and ``mbnav.nav`` / ``mbnav.sim`` are imported inside the functions so that importing
``mbnav.fitness`` stays light.
"""

from __future__ import annotations

import math
import time

import numpy as np

from mbnav.fitness.routes import resolve_route
from mbnav.fitness.scores import SNAPSHOT_INTERVAL, _pose_indices, between_snapshots, route_steering

METRICS = ("euclidean", "l1", "cosine")
CONTROLLERS = ("pm_euclidean", "pm_l1", "pm_cosine", "blind", "flyhash")
OFFSETS_DEG = tuple(range(-90, 91, 5))
# start-pose noise of the trials (mbnav.nav.Noise fields), as conf/config.yaml: 5 cm and 2°
DEFAULT_NOISE = {"start_pose": 0.05, "start_heading": math.radians(2.0)}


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
