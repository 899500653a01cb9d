"""One cell of the fitness check (world seed × route): train along the route, run every
controller's trials from shared noisy start poses, and record the rotational-familiarity
diagnostic. ``run_cell`` is the worker function (picklable by module path for a spawn pool); it
writes its result to the job's ``cell_file`` (atomically) before returning, so that an interrupted
check keeps every finished cell. The trial noise, the snapshot interval and the test-speed rule
are the app's (conf/config.yaml under conf/experiment/world_fitness.yaml).

Torch and ``mbnav.nav`` / ``mbnav.sim`` are imported inside the functions so that importing
``mbnav.fitness`` stays light.
"""

from __future__ import annotations

import math
import pickle
import time
from pathlib import Path

import numpy as np

from mbnav import DEFAULT_WORLD
from mbnav.config import fail
from mbnav.fitness.scores import between_snapshots, pose_indices, route_steering
from mbnav.io import atomic_write_bytes

METRICS = ("euclidean", "l1", "cosine")
CONTROLLERS = ("pm_euclidean", "pm_l1", "pm_cosine", "blind", "flyhash")
OFFSETS_DEG = tuple(range(-90, 91, 5))
#: The experiment of the app's config whose trial noise the check uses (conf/experiment/).
EXPERIMENT = "world_fitness"


def model_config(model: str, *, n_kc: int = 16000, kappa: float = 0.5, seed: int = 0,
                 world: str = DEFAULT_WORLD, noise: dict | None = None,
                 settings: dict | None = None):
    """The app's config (``mbnav.experiment.compose``) of one fitness model under
    ``experiment=world_fitness``: ``pm_<metric>`` (perfect memory, stored views compared by that
    metric) or ``flyhash`` (stored hashes, Hamming), with the cell's world, seed, trial ``noise``
    (``noise.*`` keys over the experiment's: 5 cm, 2°, no ω noise) and ``settings`` (dotted key
    -> number, e.g. ``{"trial.v_test": 0.2, "steering.alpha": 3.97}``; None values: the
    config's)."""
    from mbnav.experiment import compose

    if model.startswith("pm_") and model[3:] in METRICS:
        parts = ["encoder=perfect", f"readout.metric={model[3:]}"]
    elif model == "flyhash":
        parts = ["encoder=flyhash", f"encoder.n_kc={n_kc}", f"encoder.kappa={kappa}",
                 "readout.metric=hamming"]
    else:
        raise fail("model", model, f"flyhash or pm_<{'|'.join(METRICS)}>")
    given = [f"{k}={float(v)!r}" for k, v in (settings or {}).items() if v is not None]
    return compose([f"experiment={EXPERIMENT}", *parts, f"seed={seed}", f"world.name={world}",
                    *_world_defaults(), *given,
                    *(f"noise.{k}={float(v)!r}" for k, v in (noise or {}).items())])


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
            model = fh if ctrl == "flyhash" else pms[config_of(ctrl)]
            rng = np.random.default_rng([job["seed"], job["world_seed"], t])
            cfg = cfgs[config_of(ctrl)]
            res = run_trial(sim, model, training, vision=vision, v_test=v_test,
                            alpha=0.0 if ctrl == "blind" else float(cfg.steering.alpha),
                            duration=cfg.trial.duration,
                            success_radius=float(cfg.trial.success_radius),
                            noise=Noise(**cfg.noise), rng=rng)
            hit = res.collisions[0] if res.collisions else (math.nan, "")
            rows.append({"world_seed": job["world_seed"], "route": job["label"],
                         "controller": ctrl, "trial": t, **res.summary(),
                         "first_contact": hit[1], "first_contact_t": hit[0]})
            paths[ctrl].append(np.stack([res.x, res.y], axis=1).astype(np.float32))
    return rows, paths


def config_of(controller: str) -> str:
    """The model config a controller drives with (blind: Euclidean perfect memory, α = 0)."""
    return "pm_euclidean" if controller == "blind" else controller


def _familiarity(job, sim, training, vision, models) -> dict:
    """Rotational-familiarity curves (P, O) of every model at a few snapshot poses."""
    if job["familiarity_poses"] == 0:
        return {"poses": np.zeros((0, 3)), "offsets_deg": np.asarray(job["offsets_deg"], float),
                "curves": {}, "signals": {}, "steering": {}}
    from mbnav.nav.familiarity import rotational_familiarity

    interval = job["snapshot_interval"]
    poses = between_snapshots(training, job["familiarity_poses"], sim.control_dt, interval)
    curves, signals, steering = {}, {}, {}
    for name, model in models.items():
        out = rotational_familiarity(model, sim, training, poses, job["offsets_deg"], vision)
        curves[name] = np.asarray(out["novelty"], float)
        signals[name] = np.asarray(out["signal"], float)
        steering[name] = route_steering(model, sim, training, vision, job["alpha"],
                                        job["v_ratio"], interval)
    return {"poses": poses, "offsets_deg": np.asarray(job["offsets_deg"], float),
            "curves": curves, "signals": signals, "steering": steering}


def run_cell(job: dict) -> dict:
    """Train along one route in one world seed, run every controller's trials, and diagnose.

    ``job`` holds the fields ``fitness`` fills in (world, world_seed, route, trials, ...).
    Returns trial rows, familiarity curves, views along the route and the training path (its
    ``job`` without the configs), written first to ``job["cell_file"]`` where that is set.
    """
    import torch

    from mbnav.experiment import build_sim, v_test_for
    from mbnav.nav.routes import resolve_route
    from mbnav.nav.training import train
    from mbnav.nav.vision import Vision

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    cfgs, cell_file = job["configs"], job.get("cell_file")
    base = cfgs["pm_euclidean"].copy()
    base.world.seed = job["world_seed"]
    with build_sim(base) as sim:
        route = resolve_route(job["route"], sim.world, base.trial.v_train)
        vision = Vision(**base.vision)
        interval = float(base.trial.snapshot_interval)
        training = train(sim, route, vision, snapshot_interval=interval)
        pms = {f"pm_{m}": learned(cfgs[f"pm_{m}"], training.views, base.seed) for m in METRICS}
        v_train = route.speed()
        v_test = v_test_for(base, v_train)        # as mbnav.experiment.run reads it
        job = {**job, "v_ratio": v_test / v_train, "snapshot_interval": interval,
               "alpha": float(base.steering.alpha),
               "success_radius": float(base.trial.success_radius)}
        rows, paths = _trial_rows(job, sim, training, vision, pms, v_test)
        models = dict(pms)
        if "flyhash" in job["controllers"]:
            models["flyhash"] = learned(cfgs["flyhash"], training.views, cfgs["flyhash"].seed)
        fam = _familiarity(job, sim, training, vision, models)
        idx = pose_indices(len(training.snapshot_poses), job["n_views"])
        poses = np.asarray(training.snapshot_poses)[idx]
        rgb = [sim.render_at(*map(float, p)) for p in poses]
        world = sim.world.to_dict()
    job = {k: v for k, v in job.items() if k not in ("configs", "cell_file")}
    res = {"job": job, "trials": rows, "paths": paths, "familiarity": fam, "view_poses": poses,
           "rgb": rgb,
           "grey": [vision.process(im) for im in rgb], "path": np.asarray(training.path),
           "route_length": float(training.length), "world": world,
           "seconds": time.perf_counter() - t0}
    if cell_file is not None:
        atomic_write_bytes(cell_file, pickle.dumps(res, protocol=pickle.HIGHEST_PROTOCOL))
    return res


def read_cell(path: str | Path) -> dict:
    """A cell's result as ``run_cell`` wrote it (a pickle this check made in its own folder)."""
    return pickle.loads(Path(path).read_bytes())
