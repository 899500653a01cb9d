"""No data lost: atomic files, resume that skips finished trials, and a real SIGKILL mid-run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from mbnav import results as res
from mbnav.run import CONF_DIR, run

SMALL = ["route=living", "encoder.n_kc=300", "figures=false"]


def make(overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=list(overrides))


def test_atomic_write_replaces_whole_file_and_leaves_no_temporary(tmp_path):
    f = tmp_path / "a.json"
    res.atomic_write_json(f, {"x": 1})
    res.atomic_write_json(f, {"x": 2, "y": [1, 2]})
    assert json.loads(f.read_text()) == {"x": 2, "y": [1, 2]}
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_store_accepts_only_complete_trials(tmp_path):
    store = res.TrialStore(tmp_path)
    store.write(0, {"seed": 1, "final_distance": 0.5}, {"x": np.arange(3.0)})
    assert store.load(0) == {"trial": 0, "seed": 1, "final_distance": 0.5}
    js, npz = store.paths(1)
    js.write_text('{"trial": 1, "seed": ')                  # truncated json
    assert store.load(1) is None
    store.write(2, {"seed": 1}, {"x": np.arange(3.0)})
    npz2 = store.paths(2)[1]
    npz2.write_bytes(npz2.read_bytes()[:20])                # truncated npz
    assert store.load(2) is None
    (tmp_path / "trials" / ".000003.npz.123.tmp").write_bytes(b"partial")
    res.TrialStore(tmp_path)                                # reopening clears stale temporaries
    assert not list((tmp_path / "trials").glob(".*.tmp"))
    done = store.done(lambda i: {"seed": 1}, 4)
    assert sorted(done) == [0]
    with pytest.raises(ValueError, match=r"hydra.run.dir=.* is invalid: .*seed=1"):
        store.done(lambda i: {"seed": 2}, 4)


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
