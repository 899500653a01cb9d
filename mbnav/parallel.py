"""One process pool for the Python-level experiments that are not Hydra sweeps (the fitness
check's cells): ``map_jobs(fn, jobs, workers)``.

Hydra sweeps (``python -m mbnav.run -m``) get their parallelism from Hydra's launchers (joblib,
submitit); this helper is for functions called from Python. Workers are *spawned* processes (no
fork: PyBullet and torch state are not fork-safe), so ``fn`` must be importable by module path
and ``jobs`` picklable; each worker should set its own torch threads (``torch.set_num_threads(1)``).
Each worker ends as soon as the calling process is gone (killed, too), like a sweep's workers.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any

from mbnav.cli.workers import LAUNCHER_PID, exit_with_parent, process_start


def default_workers() -> int:
    """The CPU cores this process may use (``os.sched_getaffinity`` where it exists)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:      # macOS, Windows
        return os.cpu_count() or 1


def map_jobs(fn: Callable[[Any], Any], jobs: Iterable[Any], workers: int | None = None,
             name: str = "workers") -> list:
    """``[fn(j) for j in jobs]``, in order, on ``min(workers, len(jobs))`` spawned processes.

    ``workers``: None = every core (:func:`default_workers`); 1 runs inline in this process.
    ``name`` is the parameter as the caller's user types it, for the error message.
    """
    jobs = list(jobs)
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"{name}={workers!r} is invalid: must be an integer >= 1")
    n = min(workers, len(jobs))
    if n <= 1:
        return [fn(j) for j in jobs]
    parent = f"{os.getpid()}:{process_start(os.getpid())}"
    with ProcessPoolExecutor(max_workers=n, mp_context=get_context("spawn"),
                             initializer=_die_with, initargs=(parent,)) as ex:
        return list(ex.map(fn, jobs))


def _die_with(parent: str) -> None:
    """Worker initializer: end this worker as soon as the process that made the pool is gone
    (:func:`mbnav.cli.workers.exit_with_parent`), so a killed caller leaves no worker computing."""
    os.environ[LAUNCHER_PID] = parent
    exit_with_parent()
