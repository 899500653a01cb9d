"""The fitness check itself: validate the arguments, describe one job per world seed × route, run
the ones not yet in the folder (``mbnav.parallel.map_jobs``: inline or on spawned workers), and
print and write the tables and figures. Every model, the simulation, the vision pipeline, the
trial noise, speeds and gain come from the app's config (``mbnav.fitness.cells.model_config``,
``mbnav.experiment.build_model``).

The output folder resumes: ``fitness.json`` holds the check's parameters (a folder of other
parameters is refused in one line before anything runs), ``cells/s<seed>_<route>.pkl`` one
finished cell each (written atomically by the worker that computed it), so a rerun of the same
command computes only the cells that are missing; the tables and figures are then made from all
of them. A second check on the same folder waits for the first (a lock on ``.lock``).
"""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from mbnav import DEFAULT_WORLD
from mbnav.config import fail
from mbnav.fitness.cells import (
    CONTROLLERS,
    METRICS,
    OFFSETS_DEG,
    config_of,
    model_config,
    read_cell,
    run_cell,
)
from mbnav.fitness.figures import save_figures
from mbnav.fitness.tables import cell_table, format_cells, format_summary, summary_table
from mbnav.io import atomic_write_bytes, atomic_write_json, dumps, loads, read_json
from mbnav.nav.routes import resolve_route, route_label
from mbnav.parallel import default_workers, map_jobs

#: The files of an output folder (besides the tables and figures).
PARAMS_FILE = "fitness.json"
CELLS_DIR = "cells"
LOCK_FILE = ".lock"
#: The arguments of ``fitness`` that a folder's cells depend on (``fitness.json``).
PARAMS = ("trials", "world", "v_train", "v_test", "alpha", "duration", "success_radius", "noise",
          "n_kc", "kappa", "familiarity_poses", "offsets_deg", "n_views", "seed", "controllers")


def fitness(world_seeds=(0, 1, 2, 3, 4), routes=("paper", "dining_sofa"), trials: int = 10,
            *,
            world: str = DEFAULT_WORLD, v_train: float | None = None, v_test: float | None = None,
            alpha: float | None = None, duration: float | None = None,
            success_radius: float | None = None, noise: dict | None = None, n_kc: int = 16000,
            kappa: float = 0.5, familiarity_poses: int = 3, offsets_deg=OFFSETS_DEG,
            n_views: int = 8, workers: int | None = None, seed: int = 0,
            out: str | Path | None = None, controllers=CONTROLLERS,
            verbose: bool = True) -> pd.DataFrame:
    """Run the fitness check; returns ``cell_table`` (one row per seed × route × controller).

    Args:
        world_seeds: world seeds to build.  routes: route names (``mbnav.nav.ROUTES``), Route
            objects, or waypoint specs ``"x,y;x,y;..."`` planned on each world by ``plan_route``.
        trials: trials per controller per cell (start-pose noise; FlyHash W seed = trial index).
        v_train: speed for planned routes (None: the paper route's).  v_test: test speed
            (None: the config's ``trial.v_test`` rule, 0.4 × the route's training speed).
        alpha: steering gain, rad/s (None: the config's ``steering.alpha``, 3.97, the paper's
            α = 1; blind control: 0).
        duration: trial length (None: the config's, route length / v_test).
        success_radius: final distance (m) counted as success (None: the config's, 2 m).
        noise: ``noise.*`` values over conf/experiment/world_fitness.yaml's (the app's start-pose
            noise, exactly 2° of heading, no ω noise).
        n_kc, kappa: FlyHash size and sparsity.  seed: the FlyHash W of trial t is drawn from
            encoder seed ``seed + t`` (as in ``mbnav.run``), its start noise from
            ``default_rng([seed, world_seed, t])`` (shared by the controllers).
        workers: processes (None: every core; 1 runs inline).
        out: folder for cells.csv, trials.csv, summary.csv/.md, figures and the finished cells
            (None: nothing written); a rerun into it computes only the missing cells.
        controllers: a subset of CONTROLLERS to run (quick looks, e.g. pm_euclidean and blind).
    """
    if isinstance(trials, bool) or not (isinstance(trials, int) and trials >= 1):
        raise fail("trials", trials, "an integer >= 1")
    if workers is not None and (isinstance(workers, bool) or
                                not (isinstance(workers, int) and workers >= 1)):
        raise fail("workers", workers, "an integer >= 1, or None")
    if not list(world_seeds):
        raise fail("world_seeds", world_seeds, "a non-empty list of world seeds")
    if not list(routes):
        raise fail("routes", routes, "a non-empty list of routes")
    bad = [c for c in controllers if c not in CONTROLLERS]
    if bad or not list(controllers):
        raise fail("controllers", list(controllers), f"a non-empty subset of {list(CONTROLLERS)}")
    check_routes(routes, world, world_seeds, v_train)
    kw = dict(locals())
    params = _params(kw)
    if out is not None:                       # before any cell runs: a bad folder loses nothing
        from filelock import FileLock

        from mbnav.experiment.trials import writable

        out = writable(Path(out), "out")
        with FileLock(out / LOCK_FILE):
            _claim(out, params)
            return _check(kw, out, verbose)
    return _check(kw, None, verbose)


def check_routes(routes, world: str, world_seeds, v_train: float | None = None) -> None:
    """Resolve every route on every world seed's geometry (no PyBullet) so that a bad name or
    waypoint fails at once with its one-line ValueError (``route=...``), before any cell runs."""
    from mbnav.sim import make_world

    for ws in world_seeds:
        w = make_world(world, int(ws))
        for r in routes:
            resolve_route(r, w, v_train)


def _check(kw: dict, out: Path | None, verbose: bool) -> pd.DataFrame:
    from mbnav.io import remove_stale_temporaries

    settings = {"trial.v_train": kw["v_train"], "trial.v_test": kw["v_test"],
                "trial.duration": kw["duration"], "trial.success_radius": kw["success_radius"],
                "steering.alpha": kw["alpha"]}
    configs = {m: model_config(m, n_kc=kw["n_kc"], kappa=kw["kappa"], seed=kw["seed"],
                               world=kw["world"], noise=kw["noise"], settings=settings)
               for m in {*(f"pm_{k}" for k in METRICS), *map(config_of, kw["controllers"])}}
    jobs = [_job(ws, r, kw, configs, out) for ws in kw["world_seeds"] for r in kw["routes"]]
    if out is not None:
        (out / CELLS_DIR).mkdir(exist_ok=True)
        remove_stale_temporaries(out / CELLS_DIR)
    done = {i: _read(j) for i, j in enumerate(jobs)
            if j["cell_file"] is not None and j["cell_file"].is_file()}
    todo = [j for i, j in enumerate(jobs) if i not in done]
    t0 = time.perf_counter()
    workers = default_workers() if kw["workers"] is None else kw["workers"]
    computed = iter(map_jobs(run_cell, todo, workers))
    results = [done[i] if i in done else next(computed) for i in range(len(jobs))]
    cells = cell_table(results)
    summary = summary_table(cells)
    if verbose:
        print(format_cells(cells), "\n", format_summary(summary), sep="\n")
        print(f"\n{len(jobs)} cells × {len(kw['controllers'])} controllers × {kw['trials']} "
              f"trials: {len(todo)} cells computed in {time.perf_counter() - t0:.0f} s "
              f"({workers} workers), {len(done)} read from {out}")
    if out is not None:
        _write(out, results, cells, summary)
    return cells


def _read(job: dict) -> dict:
    """The finished cell of ``job``; refused in one line if it was another route of that name."""
    res = read_cell(job["cell_file"])
    if res["job"]["route"] != job["route"]:
        raise fail("out", job["cell_file"].parent.parent, f"a folder whose cell "
                   f"{job['cell_file'].name} is route {job['route']!r} (it is route "
                   f"{res['job']['route']!r}): use a new folder", as_typed=True)
    return res


def _params(kw: dict) -> dict:
    """The folder's parameters as JSON values (tuples as lists)."""
    return loads(dumps({k: kw[k] for k in PARAMS}))


def _claim(out: Path, params: dict) -> None:
    """Write ``fitness.json`` into a new folder; refuse one written with other parameters."""
    path = out / PARAMS_FILE
    if not path.is_file():
        if (out / CELLS_DIR).exists():
            raise fail("out", out, f"a folder of a fitness check with {PARAMS_FILE}, or a new "
                       f"one (it holds {CELLS_DIR}/ but no {PARAMS_FILE})", as_typed=True)
        atomic_write_json(path, params)
        return
    old = read_json(path)
    for k in sorted({*old, *params}):
        if old.get(k) != params.get(k):
            raise fail("out", out, f"a new folder or one of this check's parameters (it holds "
                       f"{k}={dumps(old.get(k))}, this check has {k}={dumps(params.get(k))})",
                       as_typed=True)


def _job(world_seed, route, kw: dict, configs: dict, out: Path | None) -> dict:
    """The picklable description of one cell for ``run_cell``; ``configs``: the app configs of
    the cell's models (``model_config``) by name; ``cell_file``: where its result goes."""
    job = {k: kw[k] for k in ("world", "trials", "familiarity_poses", "n_views", "seed")}
    label = route_label(route)
    cell = None if out is None else out / CELLS_DIR / f"s{int(world_seed)}_{label}.pkl"
    job.update(world_seed=int(world_seed), route=route, label=label,
               offsets_deg=tuple(kw["offsets_deg"]), controllers=tuple(kw["controllers"]),
               configs=configs, cell_file=cell)
    return job


def _csv(path: Path, df: pd.DataFrame) -> None:
    atomic_write_bytes(path, df.to_csv(index=False).encode())


def _write(out: Path, results, cells, summary) -> None:
    """Every table and figure written atomically (a temporary beside it, ``os.replace``)."""
    _csv(out / "trials.csv", pd.DataFrame([r for res in results for r in res["trials"]]))
    _csv(out / "cells.csv", cells)
    _csv(out / "summary.csv", summary)
    atomic_write_bytes(out / "summary.md",
                       (format_cells(cells) + "\n\n" + format_summary(summary) + "\n").encode())
    save_figures(results, out)
