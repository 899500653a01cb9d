"""One process pool for the Python-level experiments that are not Hydra sweeps (the fitness
check's cells): ``map_jobs(fn, jobs, workers)``.

Hydra sweeps (``python -m mbnav.run -m``) get their parallelism from Hydra's launchers (joblib,
submitit, whose workers :mod:`mbnav.cli.workers` ties to the launcher); this helper is for
functions called from Python, below the commands, so it imports nothing of ``mbnav``. Workers
are *spawned* processes (no fork: PyBullet and torch state are not fork-safe), so ``fn`` must be
importable by module path and ``jobs`` picklable; each worker should set its own torch threads
(``torch.set_num_threads(1)``). Each worker is a child of the caller and ends as soon as the
caller is gone (killed, too): it is then re-parented, which a daemon thread notices.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any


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
    from mbnav.config.rules import fail

    jobs = list(jobs)
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise fail(name, workers, "an integer >= 1")
    n = min(workers, len(jobs))
    if n <= 1:
        return [fn(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=n, mp_context=get_context("spawn"),
                             initializer=_die_with, initargs=(os.getpid(),)) as ex:
        return list(ex.map(fn, jobs))


def _die_with(parent: int, poll_s: float = 0.2) -> None:
    """Worker initializer: a daemon thread ends this worker (``os._exit(1)``) as soon as its
    parent, the process that made the pool, is gone (the worker is re-parented), so a killed
    caller leaves no worker computing."""
    if os.getppid() != parent:          # the caller is already gone
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="mbnav-exit-with-caller", daemon=True).start()
