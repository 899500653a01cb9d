"""Interrupting ``python -m mbnav.run`` for real: SIGKILL, SIGTERM and SIGINT of a sweep on every
launcher (joblib, submitit_local, basic) and of a single run.

Each command starts in its own session, so every process it starts (loky workers, submitit's
controller and job, whatever they start) is found by its session id, even after it has been
re-parented. Five seconds after the signal none of them may be alive. SIGINT and SIGTERM end in
one line, ``interrupted; N of M trials saved, rerun to resume``, with N the trial files on disk,
and exit status 130 and 143; nothing else on stderr after the progress bars (no traceback, no
resource-tracker warning).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="finds the processes of a session through /proc")

JOB = ["route=living", "trials=400", "figures=false", "trial.duration=3", "threads=1"]
LINE = re.compile(r"^mbnav\.run: interrupted; (\d+) of (\d+) trials saved, rerun to resume$")


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rpartition(")")[2].split()   # state, ppid, pgrp, session, ...


def session_processes(sid: int) -> list[int]:
    """Live (not zombie) processes of session ``sid``."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            fields = _stat(int(entry))
            if fields and int(fields[3]) == sid and fields[0] not in ("Z", "X"):
                out.append(int(entry))
    return out


def _trial_files(folder: Path) -> int:
    return sum(1 for _ in folder.rglob("trials/[0-9]*.json"))


def _default_sigint() -> None:
    """In the child: Ctrl-C's default, even where this test runs as a background job (whose
    shell ignores SIGINT, and children inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args: list[str], tmp_path: Path):
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    env["PYTHONUNBUFFERED"] = "1"
    out, err = open(tmp_path / "stdout", "w"), open(tmp_path / "stderr", "w")
    p = subprocess.Popen([sys.executable, "-m", "mbnav.run", *args], cwd=tmp_path, env=env,
                         stdout=out, stderr=err, start_new_session=True,
                         preexec_fn=_default_sigint)
    out.close()
    err.close()
    return p


def _wait_for_trials(p, folder: Path, n: int, timeout: float = 240.0) -> None:
    """Until ``n`` trial files are on disk (the jobs are computing)."""
    end = time.monotonic() + timeout
    while _trial_files(folder) < n:
        assert p.poll() is None, "the command ended before it was interrupted"
        assert time.monotonic() < end, f"no {n} trials in {timeout} s"
        time.sleep(0.2)


def _interrupt(p, sig: int) -> tuple[int, list[int]]:
    """Send ``sig`` to the command; return its exit status and what of its session is alive
    5 s after the signal."""
    sid = p.pid                                 # start_new_session: session id = its pid
    p.send_signal(sig)
    sent = time.monotonic()
    try:
        rc = p.wait(timeout=5)
    except subprocess.TimeoutExpired:
        rc = None
    while session_processes(sid) and time.monotonic() < sent + 5:
        time.sleep(0.1)
    alive = session_processes(sid)
    for pid in alive:                           # leave nothing behind for the next test
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    if rc is None:
        rc = p.wait(timeout=10)
    return rc, alive


def _one_line(tmp_path: Path, folder: Path, rc: int, sig: int) -> None:
    stderr = (tmp_path / "stderr").read_text()
    assert rc == 128 + sig, (rc, stderr[-3000:])
    assert "Traceback" not in stderr and "resource_tracker" not in stderr, stderr[-3000:]
    after_bars = [ln for ln in re.split(r"[\r\n]", stderr) if ln.strip()
                  and not ln.lstrip().startswith("trials:")]
    assert len(after_bars) == 1, stderr[-3000:]
    m = LINE.match(after_bars[0])
    assert m, after_bars[0]
    assert int(m.group(1)) == _trial_files(folder) >= 1


LAUNCHERS = {"joblib": [], "submitit_local": ["hydra/launcher=submitit_local"],
             "basic": ["hydra/launcher=basic"]}


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT],
                         ids=["SIGKILL", "SIGTERM", "SIGINT"])
@pytest.mark.parametrize("launcher", list(LAUNCHERS))
def test_sweep_workers_die_with_the_launcher(tmp_path, launcher, sig):
    sweep = tmp_path / "sweep"
    p = _start(["-m", *LAUNCHERS[launcher], "encoder.n_kc=300,400", *JOB,
                f"cache_dir={tmp_path / 'cache'}", f"hydra.sweep.dir={sweep}"], tmp_path)
    _wait_for_trials(p, sweep, 2)
    rc, alive = _interrupt(p, sig)
    assert alive == [], f"{launcher}: {alive} alive 5 s after {signal.Signals(sig).name}"
    if sig != signal.SIGKILL:
        _one_line(tmp_path, sweep, rc, sig)
        assert LINE.match([ln for ln in (tmp_path / "stderr").read_text().splitlines()
                           if ln.strip()][-1]).group(2) == "800"
    files = _trial_files(sweep)
    time.sleep(1.0)
    assert _trial_files(sweep) == files           # nothing computes on


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_single_run_interrupt_is_one_line(tmp_path, sig):
    run = tmp_path / "run"
    p = _start([*JOB, "encoder.n_kc=300", f"cache_dir={tmp_path / 'cache'}",
                f"hydra.run.dir={run}"], tmp_path)
    _wait_for_trials(p, run, 1)
    rc, alive = _interrupt(p, sig)
    assert alive == []
    _one_line(tmp_path, run, rc, sig)
    assert "of 400 trials saved" in (tmp_path / "stderr").read_text()
    assert "interrupted" in (run / "run.log").read_text()


@pytest.mark.slow
def test_ctrl_c_at_a_terminal_reaches_every_process_and_prints_one_line(tmp_path):
    """A terminal's Ctrl-C sends SIGINT to the whole foreground process group: launcher, loky
    workers and their resource tracker alike."""
    sweep = tmp_path / "sweep"
    p = _start(["-m", "encoder.n_kc=300,400", *JOB, f"cache_dir={tmp_path / 'cache'}",
                f"hydra.sweep.dir={sweep}"], tmp_path)
    _wait_for_trials(p, sweep, 2)
    os.killpg(p.pid, signal.SIGINT)
    rc, alive = _interrupt(p, 0)                  # signal 0: only wait and look
    assert alive == []
    _one_line(tmp_path, sweep, rc, signal.SIGINT)
