"""A Hydra sweeper for a *union* of grids (``hydra/sweeper=grids``, set in ``conf/config.yaml``).

Hydra's basic sweeper runs the cartesian product of its sweeps. The paper's Fig. 3 grid is not
one product: FlyHash has κ, LSH has no κ, perfect memory has no n_kc. ``GridsSweeper`` takes a
list ``grids`` of ``{key: sweep}`` mappings, expands each one like the basic sweeper, and
concatenates the jobs::

    hydra.sweeper.grids:
      - {encoder: flyhash, encoder.kappa: "0.05,0.1", encoder.n_kc: "250,500"}   # 4 jobs
      - {encoder: perfect}                                                     # 1 job

Overrides from the command line (and ``hydra.sweeper.params``) of a key that some grid names
replace it in those grids only (``encoder.n_kc=1000`` narrows the FlyHash and LSH grids and
leaves perfect memory alone); overrides of other keys (``trials=20``) join every grid.
With ``grids`` empty it expands like the basic sweeper. Before launching, every job's config
is composed and range-checked (:func:`mbnav.config.validate`), so a bad value in one job stops
the sweep before any job runs.

``order``: ``given`` launches the jobs in the order above; ``longest_first`` (the default of
``conf/hydra/sweeper/grids.yaml``) launches them by decreasing :func:`estimated_cost`, ties in
the given order. Hydra's joblib launcher starts the jobs in the order it receives them, as
workers free up, so the longest jobs (LSH at large N_KC) no longer start last and leave the
other cores idle at the end. Only the start order and ``hydra.job.num`` change: each job's
folder is named by its overrides (``hydra.sweep.subdir``), so results and resuming a sweep into
its folder are as before.

Hydra's plugin scan re-executes the modules it finds, ``basic_sweeper`` included, so import this
class only after ``hydra.core.plugins.Plugins.instance()`` has run (Hydra does so itself).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from omegaconf import DictConfig, OmegaConf

ORDERS = ("given", "longest_first")

# Per closed-loop step, from docs/speed.md (one core): rendering, physics, vision and novelty
# take ~2.2 ms whatever the model, of which the render and vision ~1.5 ms in the apartments
# (the tussock field's render costs ~1.8x: benchmarks/compare.py); encoding adds ~0.38 ns per
# multiply-add of LSH's dense W (N_PN·N_KC) and ~1 ns per connection of FlyHash's sparse W
# (fan_in·N_KC; the fused step). A scanning policy (steering=scan) renders and encodes
# ``samples`` more views every ``every`` periods.
STEP_MS, LSH_MS_PER_MAC, FLYHASH_MS_PER_CONNECTION = 2.2, 0.38e-6, 1.0e-6
RENDER_MS, WORLD_RENDER_MS = 1.5, {"tussocks": 2.7}


def estimated_cost(cfg: DictConfig) -> float:
    """A job's expected run time up to a common factor (the steps per trial, taken as equal):
    trials·(STEP_MS + encode ms per step + a scan's extra renders and encodes), the encoding
    ∝ N_PN·N_KC for LSH, fan_in·N_KC for FlyHash, 0 for other encoders; the render dearer in
    the tussock field. Only its order across the jobs matters."""
    enc = cfg.encoder
    name = str(enc.get("_target_", "")).rsplit(".", 1)[-1]
    n_kc = float(enc.get("n_kc", 0) or 0)
    if name == "LSH":
        n_pn = float(cfg.vision.size) * float(cfg.vision.field_width)
        encode = LSH_MS_PER_MAC * n_pn * n_kc
    elif name == "FlyHash":
        encode = FLYHASH_MS_PER_CONNECTION * float(enc.fan_in) * n_kc
    else:
        encode = 0.0
    world = cfg.get("world") or {}
    render = WORLD_RENDER_MS.get(str(world.get("name", "")), RENDER_MS)
    step = STEP_MS + (render - RENDER_MS) + encode
    steering = cfg.get("steering") or {}
    if str(steering.get("_target_", "")).endswith("ScanSteering"):
        per_period = float(steering.get("samples", 0) or 0) / max(float(steering.get("every", 1)
                                                                        or 1), 1.0)
        step += per_period * (render + encode)
    return float(cfg.trials) * step


class GridsSweeper(BasicSweeper):
    """Basic sweeper over the concatenation of several cartesian grids.

    Hydra finds it by scanning its plugin namespace, ``hydra_plugins``, where this package lives
    (the layout of Hydra's own launcher plugins).
    """

    def __init__(self, max_batch_size: int | None = None,
                 params: Mapping[str, str] | None = None,
                 grids: Sequence[Mapping[str, object]] | None = None,
                 order: str = "given") -> None:
        super().__init__(max_batch_size=max_batch_size, params=dict(params or {}))
        self.grids = [dict(g) for g in (grids or [])]
        if order not in ORDERS:
            raise ValueError(f"hydra.sweeper.order={order!r} is invalid: must be one of "
                             f"{', '.join(ORDERS)}")
        self.order = order
        self._composed: dict[tuple[str, ...], DictConfig] = {}

    def split_arguments(self, overrides: list[Override],
                        max_batch_size: int | None) -> list[list[list[str]]]:
        """Jobs of every grid (each merged with ``overrides``), deduplicated, in ``order``, in
        batches. Every job's config is composed and checked first (:meth:`check_jobs`)."""
        jobs = self._jobs(overrides)
        if self.hydra_context is not None:
            self.check_jobs(jobs)
        if self.order == "longest_first":
            jobs = sorted(jobs, key=lambda job: -estimated_cost(self._config_of(job)))  # stable
        if max_batch_size is None:
            return [jobs]
        return list(BasicSweeper.split_overrides_to_chunks(jobs, max_batch_size))

    def _jobs(self, overrides: list[Override]) -> list[list[str]]:
        if not self.grids:
            return [job for batch in BasicSweeper.split_arguments(overrides, None)
                    for job in batch]
        parser = OverridesParser.create()
        given = {o.get_key_element(): o for o in overrides}
        named = {str(k) for grid in self.grids for k in grid}
        jobs: list[list[str]] = []
        seen: set[tuple[str, ...]] = set()
        for grid in self.grids:
            own = parser.parse_overrides([f"{k}={_sweep_string(v)}" for k, v in grid.items()])
            merged = {o.get_key_element(): o for o in own}
            merged.update({k: o for k, o in given.items() if k in merged or k not in named})
            for batch in BasicSweeper.split_arguments(list(merged.values()), None):
                for job in batch:
                    if tuple(job) not in seen:
                        seen.add(tuple(job))
                        jobs.append(job)
        return jobs

    def _config_of(self, overrides: Sequence[str]) -> DictConfig:
        """The job's composed and range-checked config (composed once per sweep)."""
        from mbnav.config import validate

        key = tuple(overrides)
        if key not in self._composed:
            if self.hydra_context is None:
                raise RuntimeError("hydra.sweeper.order=longest_first composes every job's "
                                   "config: call setup() first (Hydra does)")
            cfg = self.hydra_context.config_loader.load_sweep_config(
                master_config=self.config, sweep_overrides=list(overrides))
            validate(cfg)
            self._composed[key] = cfg
        return self._composed[key]

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Compose every job of ``batch`` and check its ranges before any job starts."""
        for overrides in batch:
            self._config_of(overrides)

    def check_jobs(self, jobs: Sequence[Sequence[str]]) -> None:
        """Before any job starts or any folder is made: the launcher's settings, then every
        job's config (:func:`mbnav.experiment.check_first`: the fence, routes, folders); records the
        sweep's folder and its trials in all for the line an interrupt prints."""
        from mbnav.cli import run as app

        check_launcher(self.config)
        total, built = 0, set()
        for job in jobs:
            cfg = self._config_of(job)
            pair = (cfg.encoder.get("_target_"), cfg.readout.get("_target_"))
            app.check_first(cfg, "sweep.dir", model=pair not in built)  # each pair built once
            built.add(pair)
            total += int(cfg.trials)
        app.plan(self.config.hydra.sweep.dir, total, sweep=True)

    def sweep(self, arguments: list[str]) -> Any:
        """The basic sweeper's loop, except that a job that fails does not end the sweep: its
        overrides and its error, in one line, go to :data:`mbnav.cli.run.SWEEP_FAILURES` (printed
        under the sweep's table), and the other jobs' results stay. With HYDRA_FULL_ERROR=1
        set by the user, the first failure is raised as before."""
        from hydra.core.utils import JobStatus

        from mbnav.cli import run as app
        from mbnav.config.errors import one_line
        from mbnav.experiment import build

        if build.RAW_ERRORS:
            return super().sweep(arguments)
        assert self.config is not None and self.launcher is not None
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        sweep_dir = Path(self.config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        returns, initial_job_idx = [], 0
        while not self.is_done():
            batch = self.get_job_batch()
            results = self.launcher.launch(batch, initial_job_idx=initial_job_idx)
            for r in results:
                if r.status != JobStatus.COMPLETED:
                    err = r._return_value
                    line = one_line(err) if isinstance(err, BaseException) else str(err)
                    if isinstance(err, BaseException) and not line.split("=", 1)[0].strip():
                        line = f"{type(err).__name__}: {line}"
                    app.SWEEP_FAILURES.append((list(r.overrides or []), line))
            initial_job_idx += len(batch)
            returns.append(results)
        return returns


def check_launcher(config: DictConfig) -> None:
    """Refuse launcher settings that would fail once jobs are launched: joblib's ``n_jobs``
    must be an integer >= 1, or -1 (every core) down to -(cores) (all but |n_jobs| - 1);
    submitit's counts (timeout_min, cpus_per_task, mem_gb, ...) integers within sbatch's bounds."""
    launcher = config.hydra.get("launcher") or {}
    target = str(launcher.get("_target_", ""))
    if target.endswith("JoblibLauncher"):
        n_jobs = launcher.get("n_jobs")
        cores = os.cpu_count() or 1
        ok = isinstance(n_jobs, int) and not isinstance(n_jobs, bool) and \
            (n_jobs >= 1 or -cores <= n_jobs <= -1)
        if not ok:
            raise ValueError(f"hydra.launcher.n_jobs={n_jobs} is invalid: must be an integer "
                             f">= 1, or -1 for every core (-2 all but one, ..., down to "
                             f"-{cores})")
    if target.endswith(("SlurmLauncher", "LocalLauncher")):      # submitit: sbatch's bounds
        lowest = {"timeout_min": (1, False), "nodes": (1, False), "tasks_per_node": (1, False),
                  "cpus_per_task": (1, True), "mem_gb": (1, True),    # (minimum, null allowed)
                  "array_parallelism": (1, False), "max_num_timeout": (0, False)}
        for key, (low, nullable) in lowest.items():
            value = launcher.get(key)
            if key not in launcher or (nullable and value is None):
                continue
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                null = "null or " if nullable else ""
                raise ValueError(f"hydra.launcher.{key}={value} is invalid: must be {null}an "
                                 f"integer >= {low}")


def _sweep_string(value: object) -> str:
    """A grid value as override text: lists become ``a,b,c``; scalars stay as written."""
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ListConfig":
        return ",".join(str(v) for v in value)
    return str(value)
