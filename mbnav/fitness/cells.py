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

from mbnav import DEFAULT_WORLD
from mbnav.fitness.routes import resolve_route
from mbnav.fitness.scores import SNAPSHOT_INTERVAL, _pose_indices, between_snapshots, route_steering

METRICS = ("euclidean", "l1", "cosine")
CONTROLLERS = ("pm_euclidean", "pm_l1", "pm_cosine", "blind", "flyhash")
OFFSETS_DEG = tuple(range(-90, 91, 5))
# Trial noise as ``noise.*`` of the app's config (conf/config.yaml), overridden: start pose 5 cm
# and exactly 2° as there, but no ω noise, so that a cell's outcome depends on the world alone.
DEFAULT_NOISE = {"start_pose": 0.05, "start_heading": math.radians(2.0), "motor": 0.0}


def model_config(model: str, *, n_kc: int = 16000, kappa: float = 0.5, seed: int = 0,
                 world: str = DEFAULT_WORLD, noise: dict | None = None):
    """The app's config (``mbnav.experiment.compose``) of one fitness model:
    ``pm_<metric>`` (perfect
    memory, stored views compared by that metric) or ``flyhash`` (stored hashes, Hamming), with
    the cell's world, seed and trial ``noise`` (``noise.*`` keys over DEFAULT_NOISE)."""
    from mbnav.experiment import compose

    if model.startswith("pm_") and model[3:] in METRICS:
        parts = ["encoder=perfect", f"readout.metric={model[3:]}"]
    elif model == "flyhash":
        parts = ["encoder=flyhash", f"encoder.n_kc={n_kc}", f"encoder.kappa={kappa}",
                 "readout.metric=hamming"]
    else:
        raise ValueError(f"model={model!r} is invalid: must be flyhash or pm_<{'|'.join(METRICS)}>")
    noise = {**DEFAULT_NOISE, **(noise or {})}
    return compose([*parts, f"seed={seed}", f"world.name={world}", *_world_defaults(),
                    *(f"noise.{k}={float(v)!r}" for k, v in noise.items())])


def _world_defaults() -> list[str]:
    """``world.<knob>=null`` for every world knob: the named world keeps its own defaults."""
    import dataclasses

    from mbnav.config.schema import WorldConfig

    return [f"world.{f.name}=null" for f in dataclasses.fields(WorldConfig)
            if f.name not in ("name", "seed")]


def learned(cfg, views, seed: int):
    """``mbnav.experiment.build_model(cfg, n_pn, seed)`` after learning ``views`` (N, n_pn)."""
    import torch

    from mbnav.experiment import build_model

    x = torch.as_tensor(np.asarray(views))
    mb = build_model(cfg, x.shape[1], seed)
    mb.learn(x)
    return mb


def perfect_memory(views, metric: str):
    """Perfect memory (the pixels themselves) storing ``views`` (N, n_pn), compared by metric."""
    return learned(model_config(f"pm_{metric}"), views, 0)


def flyhash(views, n_kc: int, kappa: float, seed: int):
    """FlyHash (W seeded by ``seed``) with stored hashes and Hamming distance, storing ``views``."""
    return learned(model_config("flyhash", n_kc=n_kc, kappa=kappa), views, seed)


def _trial_rows(job, sim, training, vision, pms, v_test: float) -> tuple[list, dict]:
    """All controllers × trials of one cell; trial t shares its start-pose noise across them.
    Returns the summary rows and, per controller, the (T, 2) paths of its trials."""
    from mbnav.nav.trial import Noise, run_trial

    ctrls, cfgs = job["controllers"], job["configs"]
    rows, paths = [], {c: [] for c in ctrls}
    for t in range(job["trials"]):
        fh = (learned(cfgs["flyhash"], training.views, cfgs["flyhash"].seed + t)
              if "flyhash" in ctrls else None)
        for ctrl in ctrls:
            model = fh if ctrl == "flyhash" else pms["pm_euclidean" if ctrl == "blind" else ctrl]
            rng = np.random.default_rng([job["seed"], job["world_seed"], t])
            res = run_trial(sim, model, training, vision=vision, v_test=v_test,
                            alpha=0.0 if ctrl == "blind" else job["alpha"],
                            duration=job["duration"], success_radius=job["success_radius"],
                            noise=Noise(**cfgs[_config_of(ctrl)].noise), rng=rng)
            hit = res.collisions[0] if res.collisions else (math.nan, "")
            rows.append({"world_seed": job["world_seed"], "route": job["label"],
                         "controller": ctrl, "trial": t, **res.summary(),
                         "first_contact": hit[1], "first_contact_t": hit[0]})
            paths[ctrl].append(np.stack([res.x, res.y], axis=1).astype(np.float32))
    return rows, paths


def _config_of(controller: str) -> str:
    """The model config a controller drives with (blind: Euclidean perfect memory, α = 0)."""
    return "pm_euclidean" if controller == "blind" else controller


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

    from mbnav.experiment import build_sim
    from mbnav.nav.training import train
    from mbnav.nav.vision import Vision

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    cfgs = job["configs"]
    base = cfgs["pm_euclidean"].copy()
    base.world.seed = job["world_seed"]
    with build_sim(base) as sim:
        route = resolve_route(job["route"], sim.world, job["v_train"])
        vision = Vision(**base.vision)
        training = train(sim, route, vision, snapshot_interval=SNAPSHOT_INTERVAL)
        pms = {f"pm_{m}": learned(cfgs[f"pm_{m}"], training.views, base.seed) for m in METRICS}
        v_train = max(abs(c[0]) for c in route.commands)
        v_test = job["v_test"] or 0.4 * v_train
        job = {**job, "v_ratio": v_test / v_train}
        rows, paths = _trial_rows(job, sim, training, vision, pms, v_test)
        models = dict(pms)
        if "flyhash" in job["controllers"]:
            models["flyhash"] = learned(cfgs["flyhash"], training.views, cfgs["flyhash"].seed)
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
