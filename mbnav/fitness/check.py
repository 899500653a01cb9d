"""The fitness check itself: validate the arguments, describe one job per world seed × route, run
them (``mbnav.parallel.map_jobs``: inline or on spawned workers), and print and write the tables
and figures. Every model, the simulation, the vision pipeline and the trial noise come from the
app's config (``mbnav.fitness.cells.model_config``, ``mbnav.experiment.build_model``)."""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from mbnav import DEFAULT_WORLD
from mbnav.cli.console import output_folder
from mbnav.fitness.cells import (
    CONTROLLERS,
    METRICS,
    OFFSETS_DEG,
    _config_of,
    model_config,
    run_cell,
)
from mbnav.fitness.figures import save_figures
from mbnav.fitness.routes import check_routes, route_label
from mbnav.fitness.tables import cell_table, format_cells, format_summary, summary_table
from mbnav.io import atomic_write_bytes
from mbnav.parallel import default_workers, map_jobs


def fitness(world_seeds=(0, 1, 2, 3, 4), routes=("paper", "dining_sofa"), trials: int = 10,
            *,
            world: str = DEFAULT_WORLD, v_train: float | None = None, v_test: float | None = None,
            alpha: float = 3.97, duration: float | None = None, success_radius: float = 2.0,
            noise: dict | None = None, n_kc: int = 16000, kappa: float = 0.5,
            familiarity_poses: int = 3, offsets_deg=OFFSETS_DEG, n_views: int = 8,
            workers: int | None = None, seed: int = 0, out: str | Path | None = None,
            controllers=CONTROLLERS,
            verbose: bool = True) -> pd.DataFrame:
    """Run the fitness check; returns ``cell_table`` (one row per seed × route × controller).

    Args:
        world_seeds: world seeds to build.  routes: route names (``mbnav.nav.ROUTES``), Route
            objects, or waypoint specs ``"x,y;x,y;..."`` planned on each world by ``plan_route``.
        trials: trials per controller per cell (start-pose noise; FlyHash W seed = trial index).
        v_train: speed for planned routes (default: the paper route's).  v_test: test speed
            (default 0.4 × the route's training speed, as the paper's 0.2 / 0.5).
        alpha: steering gain, rad/s (3.97: the paper's α = 1; blind control: 0).
        duration: trial length (None: run_trial's).
        success_radius: final distance (m) counted as success.  noise: ``noise.*`` values over
            ``DEFAULT_NOISE`` (the app's start-pose noise, no ω noise).
        n_kc, kappa: FlyHash size and sparsity.  seed: the FlyHash W of trial t is drawn from
            encoder seed ``seed + t`` (as in ``mbnav.run``), its start noise from
            ``default_rng([seed, world_seed, t])`` (shared by the controllers).
        workers: processes (None: every core; 1 runs inline).
        out: folder for cells.csv, trials.csv, summary.csv/.md and figures (None: nothing written).
        controllers: a subset of CONTROLLERS to run (quick looks, e.g. pm_euclidean and blind).
    """
    if not (isinstance(trials, int) and trials >= 1):
        raise ValueError(f"trials={trials!r} is invalid: must be an integer >= 1")
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers={workers!r} is invalid: must be an integer >= 1, or None")
    if not list(world_seeds) or not list(routes):
        raise ValueError(f"world_seeds={world_seeds!r}, routes={routes!r} are invalid: "
                         "must both be non-empty")
    bad = [c for c in controllers if c not in CONTROLLERS]
    if bad or not list(controllers):
        raise ValueError(f"controllers={list(controllers)!r} is invalid: must be a non-empty "
                         f"subset of {list(CONTROLLERS)}")
    check_routes(routes, world, world_seeds, v_train)
    if out is not None:                       # before any cell runs: a bad folder loses nothing
        output_folder("out", out)
    kw = dict(locals())
    configs = {m: model_config(m, n_kc=n_kc, kappa=kappa, seed=seed, world=world, noise=noise)
               for m in {*(f"pm_{k}" for k in METRICS), *map(_config_of, controllers)}}
    jobs = [_job(ws, r, kw, configs) for ws in world_seeds for r in routes]
    t0 = time.perf_counter()
    workers = default_workers() if workers is None else workers
    results = map_jobs(run_cell, jobs, workers)
    cells = cell_table(results)
    summary = summary_table(cells)
    if verbose:
        print(format_cells(cells), "\n", format_summary(summary), sep="\n")
        print(f"\n{len(jobs)} cells × {len(controllers)} controllers × {trials} trials in "
              f"{time.perf_counter() - t0:.0f} s ({workers} workers)")
    if out is not None:
        _write(Path(out), results, cells, summary)
    return cells


def _job(world_seed, route, kw: dict, configs: dict) -> dict:
    """The picklable description of one cell for ``run_cell``; ``configs``: the app configs of
    the cell's models (``model_config``) by name."""
    job = {k: kw[k] for k in ("world", "trials", "v_train", "alpha", "duration", "success_radius",
                              "familiarity_poses", "n_views", "seed")}
    job.update(world_seed=int(world_seed), route=route, label=route_label(route),
               offsets_deg=tuple(kw["offsets_deg"]), controllers=tuple(kw["controllers"]),
               configs=configs, v_test=kw["v_test"])
    return job


def _csv(path: Path, df: pd.DataFrame) -> None:
    atomic_write_bytes(path, df.to_csv(index=False).encode())


def _write(out: Path, results, cells, summary) -> None:
    """Every table and figure written atomically (a temporary beside it, ``os.replace``)."""
    out.mkdir(parents=True, exist_ok=True)
    _csv(out / "trials.csv", pd.DataFrame([r for res in results for r in res["trials"]]))
    _csv(out / "cells.csv", cells)
    _csv(out / "summary.csv", summary)
    atomic_write_bytes(out / "summary.md",
                       (format_cells(cells) + "\n\n" + format_summary(summary) + "\n").encode())
    save_figures(results, out)
