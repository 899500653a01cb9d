"""Multiruns for real: experiment=smoke on joblib (2 jobs) and one job on submitit_local."""

from __future__ import annotations

import os
import subprocess
import sys

import pandas as pd
import pytest

from mbnav.analysis import load_results


def _multirun(args, cwd):
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    p = subprocess.run([sys.executable, "-m", "mbnav.run", "-m", *args], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    return p


@pytest.mark.slow
def test_joblib_two_jobs(tmp_path):
    sweep = tmp_path / "sweep"
    p = _multirun(["experiment=smoke", f"hydra.sweep.dir={sweep}"], tmp_path)
    assert "Joblib.Parallel" in p.stdout + p.stderr
    runs = sorted(d.name for d in sweep.iterdir() if d.is_dir() and not d.name.startswith("."))
    assert runs == ["encoder.n_kc=500,encoder=flyhash", "encoder.n_kc=500,encoder=lsh"]
    for run in runs:
        assert len(pd.read_csv(sweep / run / "trials.csv")) == 2
    df = load_results(sweep)                         # the multirun folder as one table
    assert len(df) == 4 and set(df["encoder"]) == {"FlyHash", "LSH"}
    assert p.stdout.count("success rate") == 2                 # each job's table
    assert "2 configurations, 4 trials in" in p.stdout          # the sweep's table (callback)


@pytest.mark.slow
def test_submitit_local_one_job(tmp_path):
    sweep = tmp_path / "sweep"
    _multirun(["hydra/launcher=submitit_local", "route=living", "encoder.n_kc=300", "trials=1",
               "figures=false", f"hydra.sweep.dir={sweep}"], tmp_path)
    run = sweep / "encoder.n_kc=300,route=living"
    df = pd.read_csv(run / "trials.csv")
    assert len(df) == 1 and df["encoder.n_kc"].iloc[0] == 300
    assert (sweep / ".submitit").is_dir() and (run / ".hydra" / "config.yaml").is_file()
