"""No data lost: atomic files, resume that skips finished trials, and a real SIGKILL mid-run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from mbnav import results as res
from mbnav import run_folder as rf
from mbnav.experiment import CONF_DIR, run
from mbnav.io import atomic_write_json, load_npz, loads

SMALL = ["route=living", "encoder.n_kc=300", "figures=false"]


def make(overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=list(overrides))


def test_atomic_write_replaces_whole_file_and_leaves_no_temporary(tmp_path):
    f = tmp_path / "a.json"
    atomic_write_json(f, {"x": 1})
    atomic_write_json(f, {"x": 2, "y": [1, 2]})
    assert json.loads(f.read_text()) == {"x": 2, "y": [1, 2]}
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


ROW = {"seed": 1, "success": True, "final_distance": 0.5}


def test_store_accepts_only_complete_trials(tmp_path, caplog):
    store = rf.RunFolder(tmp_path).trials()
    store.write(0, ROW, {"x": np.arange(3.0)})
    assert store.load(0) == {"trial": 0, **ROW}
    js, npz = store.paths(1)
    js.write_text('{"trial": 1, "seed": ')                  # truncated json
    assert store.load(1) is None
    store.write(2, ROW, {"x": np.arange(3.0)})
    npz2 = store.paths(2)[1]
    npz2.write_bytes(npz2.read_bytes()[:20])                # truncated npz
    assert store.load(2) is None
    done = store.done(lambda i: {"seed": 1}, 4)
    assert sorted(done) == [0]
    with pytest.raises(ValueError, match=r"hydra.run.dir=.* is invalid: .*seed=1"):
        store.done(lambda i: {"seed": 2}, 4)


def test_corrupt_member_data_and_missing_keys_are_corrupt_files(tmp_path, caplog):
    store = rf.RunFolder(tmp_path).trials()
    store.write(0, ROW, {"x": np.arange(1000.0)})
    npz = store.paths(0)[1]
    data = bytearray(npz.read_bytes())
    mid = len(data) // 2                      # inside the member's deflate stream
    data[mid:mid + 8] = bytes(b ^ 0xFF for b in data[mid:mid + 8])
    npz.write_bytes(bytes(data))
    with np.load(npz) as z:
        assert z.files == ["x"]               # the zip directory is intact
    assert store.load(0) is None
    store.paths(1)[0].write_text('{"trial": 1}')            # missing keys: corrupt, not mismatch
    store.paths(1)[1].write_bytes(store.paths(0)[1].read_bytes())
    caplog.clear()
    assert store.done(lambda i: {"seed": 2}, 2) == {}
    said = [r.getMessage() for r in caplog.records]
    assert any("000000.npz' is invalid: must be a whole .npz, it is corrupt" in m
               for m in said), said
    assert any("000001.json is corrupt (no key 'success')" in m for m in said), said


def test_strict_json_and_finite_rows(tmp_path):
    with pytest.raises(ValueError, match="JSON"):
        atomic_write_json(tmp_path / "a.json", {"x": float("inf")})
    assert not list(tmp_path.iterdir())
    store = rf.RunFolder(tmp_path).trials()
    with pytest.raises(RuntimeError, match="final_distance=nan is not finite"):
        store.write(0, {**ROW, "final_distance": float("nan")}, {"x": np.arange(3.0)})
    (tmp_path / "b.json").write_text('{"x": NaN}')
    with pytest.raises(ValueError, match="strict JSON"):
        loads((tmp_path / "b.json").read_text())


def test_only_stale_temporaries_are_removed(tmp_path):
    trials = tmp_path / "trials"
    trials.mkdir()
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True).stdout.strip()
        live = trials / f".000003.npz.{child.pid}.abcd0123.tmp"
        stale = trials / f".000004.npz.{dead}.abcd0123.tmp"
        old = trials / ".000005.npz.123.tmp"               # the old naming: no owner
        for f in (live, stale, old):
            f.write_bytes(b"partial")
        rf.RunFolder(tmp_path).trials()
        assert live.exists() and not stale.exists() and not old.exists()
    finally:
        child.kill()
        child.wait()


def test_flatten_nested_config():
    flat = res.flatten({"encoder": {"n_kc": 5, "_target_": "X"}, "seed": 0, "l": [1, 2]})
    assert flat == {"encoder.n_kc": 5, "encoder._target_": "X", "seed": 0, "l": "[1, 2]"}


def test_rerun_skips_done_trials_and_extends(tmp_path):
    cache = f"cache_dir={tmp_path / 'cache'}"
    run_dir = tmp_path / "run"
    run(make([*SMALL, cache, "trials=2"]), run_dir)
    first = {i: (run_dir / f"trials/{i:06d}.json").stat().st_mtime_ns for i in (0, 1)}
    out = run(make([*SMALL, cache, "trials=3"]), run_dir)
    assert {i: (run_dir / f"trials/{i:06d}.json").stat().st_mtime_ns for i in (0, 1)} == first
    df = pd.read_csv(run_dir / "trials.csv")
    assert list(df["trial"]) == [0, 1, 2] and len(out["rows"]) == 3
    with pytest.raises(ValueError, match="seed"):          # another config: refuse to mix
        run(make([*SMALL, cache, "trials=3", "seed=7"]), run_dir)


@pytest.mark.slow
def test_sigkill_of_a_sweep_loses_only_trials_in_flight(tmp_path):
    """SIGKILL a 2-job joblib sweep (its whole process group) once trials are on disk; the same
    command again completes both tables, keeps the finished trials and duplicates none."""
    n = 3
    sweep = tmp_path / "sweep"
    args = [sys.executable, "-m", "mbnav.run", "-m", "encoder=flyhash,lsh", *SMALL,
            f"trials={n}", f"hydra.sweep.dir={sweep}", f"cache_dir={tmp_path / 'cache'}"]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    written = lambda: sorted(sweep.glob("*/trials/*.json"))  # noqa: E731
    proc = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(written()) < 2:
            assert proc.poll() is None, "sweep ended before it could be killed"
            assert time.monotonic() < deadline, "no trials written in 120 s"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)                 # parent and joblib workers
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    kept = {p: p.read_bytes() for p in written()}
    assert 2 <= len(kept) < 2 * n

    p = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    for path, data in kept.items():                         # finished trials were not redone
        assert path.read_bytes() == data
    runs = sorted(d for d in sweep.iterdir() if d.is_dir() and not d.name.startswith("."))
    assert [d.name for d in runs] == ["encoder.n_kc=300,encoder=flyhash,route=living",
                                      "encoder.n_kc=300,encoder=lsh,route=living"]
    for run_dir in runs:
        df = pd.read_csv(run_dir / "trials.csv")
        assert list(df["trial"]) == list(range(n))
        assert len(list((run_dir / "trials").glob("*.json"))) == n


def test_resume_recomputes_a_corrupt_trial_and_a_corrupt_cache(tmp_path, caplog):
    cache = tmp_path / "cache"
    run_dir = tmp_path / "run"
    first = run(make([*SMALL, f"cache_dir={cache}", "trials=2"]), run_dir)
    assert first["computed"] == [0, 1]
    js, npz = rf.RunFolder(run_dir).trial_paths(1)
    row, data = json.loads(js.read_text()), bytearray(npz.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 8] = bytes(b ^ 0xFF for b in data[mid:mid + 8])     # member data, not the dir
    npz.write_bytes(bytes(data))
    (cached,) = cache.glob("training_*.npz")
    cached.write_bytes(cached.read_bytes()[: cached.stat().st_size // 2])   # truncated cache
    caplog.clear()
    again = run(make([*SMALL, f"cache_dir={cache}", "trials=2"]), run_dir)
    said = " ".join(r.getMessage() for r in caplog.records)
    assert again["computed"] == [1] and "000001.npz" in said and "rebuilding" in said
    timing = "time_per_step_s"
    assert {k: v for k, v in json.loads(js.read_text()).items() if k != timing} == \
        {k: v for k, v in row.items() if k != timing}                     # the same trial again
    load_npz(npz) and load_npz(cached)                            # both whole again


def test_smaller_trials_on_a_finished_folder_keeps_every_trial(tmp_path, caplog):
    run_dir = tmp_path / "run"
    run(make([*SMALL, f"cache_dir={tmp_path / 'cache'}", "trials=3"]), run_dir)
    caplog.clear()
    out = run(make([*SMALL, f"cache_dir={tmp_path / 'cache'}", "trials=2"]), run_dir)
    assert out["computed"] == [] and len(out["rows"]) == 3
    assert list(pd.read_csv(run_dir / "trials.csv")["trial"]) == [0, 1, 2]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["n_trials"] == 3 and "trials=2" in summary["note"]
    assert any("also holds 1 finished trial" in r.getMessage() for r in caplog.records)


_RUN_ONE = """
import json, sys
from hydra import compose, initialize_config_dir
from mbnav.experiment import CONF_DIR, run
with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
    cfg = compose("config", overrides=sys.argv[2:])
print(json.dumps(run(cfg, sys.argv[1])["computed"]))
"""


def test_two_processes_on_one_folder_lose_nothing_and_compute_nothing_twice(tmp_path):
    run_dir = tmp_path / "run"
    cache = tmp_path / "cache"
    args = [sys.executable, "-c", _RUN_ONE, str(run_dir), *SMALL, f"cache_dir={cache}",
            "trials=2"]
    procs = [subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=600) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [e[-2000:] for _, e in outs]
    computed = [json.loads(o.strip().splitlines()[-1]) for o, _ in outs]
    assert sorted(computed[0] + computed[1]) == [0, 1], computed         # each trial once
    assert any("in use by another process" in e for _, e in outs)
    assert list(pd.read_csv(run_dir / "trials.csv")["trial"]) == [0, 1]
    assert not list((run_dir / "trials").glob(".*.tmp"))


def _session_pids(sid: int) -> list[int]:
    """Live processes of session ``sid`` (zombies excluded), from /proc."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


@pytest.mark.slow
def test_sigkill_of_the_sweep_process_leaves_no_worker(tmp_path):
    """SIGKILL only the main process of a joblib sweep: its workers see their parent die and
    exit; after 5 s no process of the sweep is alive."""
    sweep = tmp_path / "sweep"
    args = [sys.executable, "-m", "mbnav.run", "-m", "encoder=flyhash,lsh", *SMALL, "trials=20",
            f"hydra.sweep.dir={sweep}", f"cache_dir={tmp_path / 'cache'}"]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    proc = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 180
        while len(list(sweep.glob("*/trials/*.json"))) < 2:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        assert len(_session_pids(proc.pid)) >= 3              # main + two workers at least
        proc.kill()                                          # the main process only
        proc.wait(timeout=30)
        time.sleep(5)
        left = _session_pids(proc.pid)
        assert left == [], [Path(f"/proc/{p}/cmdline").read_bytes()[:200] for p in left]
    finally:
        for pid in _session_pids(proc.pid):
            os.kill(pid, signal.SIGKILL)
