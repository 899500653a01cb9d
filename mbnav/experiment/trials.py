"""``run(cfg)``: train on the route, run (or resume) the trials, write the run folder.

Trial ``i`` builds its own mushroom body: encoder seed ``seed + i`` (its own random W) and noise
from ``np.random.default_rng([seed, i])``, so any trial can be recomputed alone and a rerun
into the same folder skips the trials already written (mbnav.run_folder).
"""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig
from tqdm import tqdm

from mbnav import results as res
from mbnav.config import fail
from mbnav.config.validation import validate
from mbnav.experiment.build import (
    build_model,
    build_sim,
    build_steering,
    keyed,
    scaled_route,
    training_views,
    v_test_for,
)
from mbnav.experiment.compose import cache_dir, config_defaults, trial_params
from mbnav.run_folder import RunFolder

log = logging.getLogger(__name__)


def write_world_and_training(run_dir: str | Path | RunFolder, sim, route, training) -> None:
    """``world.json`` (the world plus the route's name, start, end, length) and
    ``training.npz`` (the route's path and views) of the run folder."""
    folder = run_dir if isinstance(run_dir, RunFolder) else RunFolder(run_dir)
    world = sim.world.to_dict()
    world["route"] = {"name": route.name, "start": [float(v) for v in route.start],
                      "end": [float(v) for v in training.end], "length": float(training.length)}
    folder.write_world(world)
    folder.write_training(training.path, training.snapshot_poses, training.views)


def output_dir() -> Path:
    if not HydraConfig.initialized():
        raise fail("run_dir", None, "a folder when run() is called outside a Hydra job")
    return Path(HydraConfig.get().runtime.output_dir)


def writable(folder: Path, key: str = "hydra.run.dir") -> Path:
    """``folder``, created if needed, after writing and deleting a uniquely named probe file."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write_test.", suffix=".tmp"):
            pass
    except OSError as err:
        raise fail(key, folder, f"a writable folder ({err.strerror or err})",
                   as_typed=True) from None
    return folder
def run(cfg: DictConfig, run_dir: str | Path | None = None) -> dict:
    """Run (or resume) ``cfg.trials`` trials into ``run_dir`` (default: Hydra's output folder).

    Returns ``{"run_dir", "rows", "summary", "computed"}`` (``computed``: the trials this call
    ran; the others were on disk); writes the files of docs/architecture.md through
    :class:`mbnav.run_folder.RunFolder`. The folder is locked meanwhile (``RunFolder.lock()``):
    a second process waits, then resumes. The folder belongs to one config (``config.json``,
    ``RunFolder.claim``): a run of another is refused in one line before anything is computed,
    unless ``fresh=true`` moves the earlier files aside; keys added to the config since count
    at :func:`config_defaults`.
    """
    validate(cfg)
    import torch

    from mbnav.analysis import save_run_figures, wilson_interval
    from mbnav.nav import Noise, Vision
    from mbnav.nav.noise import check_camera_height, check_neural
    from mbnav.nav.routes import allowed_names, route_kind

    run_dir = writable(Path(run_dir) if run_dir is not None else output_dir())
    cache = cache_dir(cfg)
    if cache is not None:
        writable(Path(cache), "cache_dir")
    torch.set_num_threads(cfg.threads)
    vision = keyed(cfg, ("vision",), Vision, **cfg.vision)
    n_pn = int(cfg.vision.size * cfg.vision.field_width)
    probe = build_model(cfg, n_pn, cfg.seed)             # bad model settings fail before training
    build_steering(cfg)                                  # and bad steering settings
    if cfg.route.get("train_name") is not None and route_kind(cfg.route.train_name) is None:
        raise fail("route.train_name", cfg.route.train_name, f"null, {allowed_names()}")
    route, v_train = scaled_route(cfg, cfg.physics.control_dt)
    v_test = v_test_for(cfg, v_train)
    params_of = lambda i: trial_params(  # noqa: E731
        cfg, i, n_pn, probe.encoder.n_out, v_train, v_test)
    noise = Noise(**cfg.noise)
    check_camera_height(noise, cfg.camera.camera_height)  # the test camera: in (0, 3] m
    check_neural(noise, probe)                           # KC swaps: binary encoders only
    folder = RunFolder(run_dir)
    with folder.lock():              # a second process on this folder waits here
        defaults = config_defaults(cfg)
        default = lambda key: defaults.get(key, res.ABSENT)  # noqa: E731
        try:
            recorded = folder.claim(params_of(0), default, fresh=bool(cfg.get("fresh")))
            store = folder.trials()
            rows, note = store.done_and_beyond(params_of, cfg.trials, default)
        except ValueError:
            folder.restore_hydra_record()   # Hydra rewrote .hydra/ for this refused command
            raise
        if recorded != res.trial_defining(params_of(0)):  # first run, or keys added since
            folder.write_config(params_of(0))
        folder.keep_hydra_record()
        todo = [i for i in range(cfg.trials) if i not in rows]
        sim = build_sim(cfg)
        try:
            training = training_views(cfg, sim, route, vision, v_train)
            write_world_and_training(folder, sim, route, training)
            if rows:
                log.info("resuming %s: %d of %d trials already done", run_dir, len(rows),
                         cfg.trials)
            for i in tqdm(todo, desc="trials", unit="trial", total=cfg.trials,
                          initial=cfg.trials - len(todo), dynamic_ncols=True):
                rows[i] = one_trial(cfg, i, n_pn, sim, training, vision, noise, v_test,
                                     params_of(i))
                store.write(i, rows[i], rows[i].pop("_arrays"))
        finally:
            sim.close()
        ordered = [rows[i] for i in sorted(rows)]
        folder.write_table(ordered)
        summary = res.summarize(ordered, wilson_interval)
        summary["params"] = {k: v for k, v in params_of(0).items() if k != "encoder.seed"}
        if note:
            summary["note"] = note
        folder.write_summary(summary)
        if cfg.figures:
            save_run_figures(run_dir, frame=cfg.frame)
    return {"run_dir": run_dir, "rows": ordered, "summary": summary, "computed": todo}


def one_trial(cfg, i, n_pn, sim, training, vision, noise, v_test, params) -> dict:
    """Trial ``i``: a fresh model (encoder seed ``seed + i``) learns the route, then drives."""
    from mbnav.models.readout_capacity import capacity_stats
    from mbnav.nav import run_trial

    model = build_model(cfg, n_pn, cfg.seed + i)        # run_trial resets it and learns the views
    result = run_trial(sim, model, training, vision=vision, v_test=v_test,
                       steering=build_steering(cfg), duration=cfg.trial.duration,
                       success_radius=cfg.trial.success_radius, noise=noise,
                       rng=np.random.default_rng([cfg.seed, i]))
    bits = model.size_bits()
    row = {res.TRIAL: i, **params, **result.summary(), **capacity_stats(model, seed=cfg.seed + i),
           "n_views": len(training.views), "route_length": training.route.length(),
           "weights_bits": bits["weights"], "memory_bits": bits["memory"],
           "entropy_bound_bits": bits["entropy_bound"],
           "memory_compressed_bits": getattr(model.readout, "compressed_bits", lambda: None)(),
           "success_radius": cfg.trial.success_radius}
    row["_arrays"] = result.arrays()
    return row
