"""Worker processes end with their launcher: no orphan computes on after a killed sweep.

``python -m mbnav.run`` records its pid and start time in ``MBNAV_LAUNCHER_PID`` (``pid:start``,
:func:`mark_launcher`) before Hydra launches any job; every process it starts inherits it. A job
that runs in another process calls :func:`exit_with_parent` (``mbnav.run`` does so when it is
imported there, and again in ``main``), which starts one daemon thread per process that polls
every ``poll_s`` seconds and ends the process (``os._exit(1)``) as soon as

- the launcher itself is gone (no such pid, a zombie, or the pid reused by a process with another
  start time), or
- the worker's own parent has changed (it died and the worker was re-parented).

The launcher is watched by pid, not as the parent, because the process tree differs by
launcher: joblib's loky workers are children of the launcher, but submitit_local's job is a
child of a submitit controller (``python -m submitit.local._local``), itself the launcher's
child; after a SIGKILL of the launcher the controller is re-parented and lives on, waiting for
its job. Once the job has ended, the controller ends too. Files stay whole (every write is
atomic, :mod:`mbnav.io`) and the next run removes the dead writer's temporaries, so the killed
jobs resume like any interrupted run.

An interrupted launcher (Ctrl-C, SIGTERM) first ends what it started (:func:`stop_descendants`),
so that the trials it then counts on disk are all that the interrupt saved.
"""

from __future__ import annotations

import os
import signal
import threading
import time

LAUNCHER_PID = "MBNAV_LAUNCHER_PID"
_WATCHING = False


def _stat(pid: int) -> tuple[str, str] | None:
    """(state, start time in clock ticks) of ``pid`` from /proc; None if there is no such
    process. Raises OSError where /proc does not exist."""
    try:
        text = open(f"/proc/{pid}/stat", encoding="ascii", errors="replace").read()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text.rpartition(")")[2].split()      # the name may hold spaces and parentheses
    return fields[0], fields[19]


def process_start(pid: int) -> str:
    """``pid``'s start time as /proc gives it ("" where there is no /proc)."""
    try:
        stat = _stat(pid)
    except OSError:
        return ""
    return stat[1] if stat else ""


def mark_launcher() -> str:
    """Record this process as the launcher that workers watch; return the recorded value."""
    value = f"{os.getpid()}:{process_start(os.getpid())}"
    os.environ[LAUNCHER_PID] = value
    return value


def _parse(value: str) -> tuple[int, str] | None:
    pid, _, start = value.partition(":")
    try:
        return int(pid), start
    except ValueError:
        return None


def alive(pid: int, start: str = "") -> bool:
    """Whether process ``pid`` runs (not a zombie) and, if ``start`` is given, started then."""
    try:
        stat = _stat(pid)
    except OSError:                     # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True
    if stat is None:
        return False
    state, started = stat
    return state not in ("Z", "X", "x") and (not start or started == start)


def exit_with_parent(poll_s: float = 0.2) -> bool:
    """In a worker process, start the launcher-death watch (once); return whether it runs."""
    global _WATCHING
    launcher = _parse(os.environ.get(LAUNCHER_PID, ""))
    if launcher is None or launcher[0] == os.getpid():
        return False          # no launcher (run() called from Python), or the launcher itself
    if _WATCHING:
        return True
    _WATCHING = True
    pid, start = launcher
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent and alive(pid, start):
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="mbnav-exit-with-parent", daemon=True).start()
    return True


def _children_map() -> dict[int, list[int]]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = open(f"/proc/{entry}/stat", encoding="ascii",
                              errors="replace").read().rpartition(")")[2].split()
            except OSError:
                continue
            children.setdefault(int(fields[1]), []).append(int(entry))
    return children


def _cmdline(pid: int) -> str:
    try:
        return open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode(
            errors="replace")
    except OSError:
        return ""


def stop_descendants(timeout: float = 5.0) -> list[int]:
    """SIGKILL every process this one started, and theirs (a sweep's workers, submitit's
    controllers and jobs), except the multiprocessing resource trackers, which remove what the
    killed workers leave; wait up to ``timeout`` s for them to end. For an interrupted launcher,
    so that the trials it counts are all that will be saved. Returns the pids signalled (none
    where there is no /proc)."""
    if not os.path.isdir("/proc"):
        return []
    tree, todo, found = _children_map(), [os.getpid()], []
    while todo:
        for child in tree.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    found = [pid for pid in found if "resource_tracker" not in _cmdline(pid)]
    for pid in found:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    end = time.monotonic() + timeout
    while any(alive(pid) for pid in found) and time.monotonic() < end:
        for pid in found:                          # reap this process's own children
            try:
                os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:
                pass
        time.sleep(0.05)
    return found
