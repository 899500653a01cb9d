"""mbnav.parallel.map_jobs: the one process pool of the Python-level experiments."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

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


@pytest.mark.slow
def test_workers_end_when_the_caller_is_killed(tmp_path):
    """SIGKILL the caller while its two workers sleep in a job: neither outlives it by 5 s."""
    script = ("import time; from mbnav.parallel import map_jobs; "
              "map_jobs(time.sleep, [600, 600], workers=2)")
    p = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    workers: list[int] = []
    end = time.monotonic() + 120
    while len(workers) < 2 and time.monotonic() < end:      # the pool's two spawned workers
        time.sleep(0.2)
        workers = [int(pid) for pid in os.listdir("/proc") if pid.isdigit() and
                   _session(int(pid)) == p.pid and int(pid) != p.pid
                   and "spawn_main" in _cmdline(int(pid))]
    assert len(workers) == 2
    time.sleep(1.0)                                           # the workers are in their jobs
    p.send_signal(signal.SIGKILL)
    p.wait()
    time.sleep(5)
    alive = [pid for pid in workers if _session(pid) == p.pid]
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    assert alive == []


def _stat(pid: int) -> list[str]:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rpartition(")")[2].split()
    except OSError:
        return []


def _session(pid: int) -> int | None:
    fields = _stat(pid)
    return int(fields[3]) if fields and fields[0] not in ("Z", "X") else None


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""
