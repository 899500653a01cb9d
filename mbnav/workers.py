"""Worker processes end with their launcher: no orphan computes on after a SIGKILLed sweep.

``python -m mbnav.run`` records its pid in ``MBNAV_LAUNCHER_PID`` before Hydra launches any job.
A job that runs in another process (a joblib/loky worker, a submitit job) calls
:func:`exit_with_parent`, which starts one daemon thread per process that polls
``os.getppid()`` every ``poll_s`` seconds and ends the process (``os._exit(1)``) as soon as the
parent has changed, i.e. the parent died and the worker was re-parented. Files stay whole (every
write is atomic, :mod:`mbnav.io`) and the next run removes the dead writer's temporaries, so
the killed jobs resume like any interrupted run.
"""

from __future__ import annotations

import os
import threading
import time

LAUNCHER_PID = "MBNAV_LAUNCHER_PID"
_WATCHING = False


def exit_with_parent(poll_s: float = 0.2) -> bool:
    """In a worker process, start the parent-death watch (once); return whether it runs."""
    global _WATCHING
    launcher = os.environ.get(LAUNCHER_PID)
    if launcher is None or launcher == str(os.getpid()):
        return False          # the launcher itself, or run() called from Python
    if _WATCHING:
        return True
    _WATCHING = True
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent and parent != 1:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="mbnav-exit-with-parent", daemon=True).start()
    return True
