"""mbnav.parallel.map_jobs: the one process pool of the Python-level experiments."""

from __future__ import annotations

import math
import os

import pytest

from mbnav.parallel import default_workers, map_jobs


def test_map_jobs_on_spawned_workers_keeps_order_and_runs_elsewhere():
    jobs = [5, 3, 8, 1]
    assert map_jobs(math.factorial, jobs, workers=2) == [120, 6, 40320, 1]
    pids = set(map_jobs(_pid, range(4), workers=3))
    assert os.getpid() not in pids                       # really in other processes
    assert map_jobs(_pid, range(3), workers=1) == [os.getpid()] * 3   # 1: inline


def _pid(_):
    return os.getpid()


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_map_jobs_bad_workers(workers):
    with pytest.raises(ValueError, match=r"^--workers=.* is invalid: must be an integer >= 1"):
        map_jobs(abs, [1], workers, name="--workers")


def test_default_workers_is_positive():
    assert default_workers() >= 1
