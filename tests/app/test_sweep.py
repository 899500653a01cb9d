"""Multiruns for real: experiment=smoke on joblib (2 jobs) and one job on submitit_local; the
sweeper's job order."""

from __future__ import annotations

import os
import subprocess
import sys

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from mbnav.analysis import load_results
from mbnav.experiment import CONF_DIR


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


def _paper_fig3_jobs() -> list[list[str]]:
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=["experiment=paper_fig3"], return_hydra_config=True)
        assert cfg.hydra.sweeper.order == "longest_first"              # the default
        from hydra_plugins.mbnav_sweeper import GridsSweeper  # after Hydra's plugin scan

        sweeper = GridsSweeper(grids=OmegaConf.to_container(cfg.hydra.sweeper.grids))
        parsed = OverridesParser.create().parse_overrides(["experiment=paper_fig3"])
        jobs = sweeper.split_arguments(parsed, None)[0]
        return [(job, compose("config", overrides=job)) for job in jobs]


def test_longest_first_starts_the_large_lsh_jobs_first():
    """The cost estimate ranks paper_fig3's LSH jobs at 32,000 and 16,000 KCs first; equal
    estimates (FlyHash at three κ) keep the grids' order."""
    from hydra_plugins.mbnav_sweeper import estimated_cost

    given = _paper_fig3_jobs()
    ranked = sorted(given, key=lambda jc: -estimated_cost(jc[1]))
    first = [(c.encoder._target_.rsplit(".", 1)[-1], c.encoder.n_kc) for _, c in ranked[:2]]
    assert first == [("LSH", 32000), ("LSH", 16000)]
    fly32k = [job for job, c in ranked if "encoder.n_kc=32000" in job and "encoder=flyhash" in job]
    assert fly32k == [job for job, _ in given if job in fly32k]                 # stable
    assert ranked[-1][0] == ["encoder=perfect", "experiment=paper_fig3"]


def _job_order(stdout: str) -> list[str]:
    return [line.split(" : ", 1)[1].split()[0] for line in stdout.splitlines()
            if "\t#" in line and " : " in line]


@pytest.mark.slow
def test_sweep_order_changes_only_the_start_order(tmp_path):
    """experiment=smoke for real, 1 trial a job: longest_first (the default) starts LSH first,
    order=given FlyHash first; the folders are the same, and a rerun resumes them."""
    runs = {}
    for order in ("longest_first", "given"):
        sweep = tmp_path / order
        p = _multirun(["experiment=smoke", "trials=1", f"hydra.sweeper.order={order}",
                       f"hydra.sweep.dir={sweep}"], tmp_path)
        out = p.stdout + p.stderr
        expected = ["encoder=lsh", "encoder=flyhash"]
        assert _job_order(out) == (expected if order == "longest_first" else expected[::-1])
        runs[order] = sorted(d.name for d in sweep.iterdir() if d.is_dir())
        assert len(load_results(sweep)) == 2
    assert runs["longest_first"] == runs["given"] == ["encoder.n_kc=500,encoder=flyhash",
                                                      "encoder.n_kc=500,encoder=lsh"]
    again = _multirun(["experiment=smoke", "trials=1", f"hydra.sweep.dir={tmp_path / 'given'}"],
                      tmp_path)
    assert (again.stdout + again.stderr).count("1 of 1 trials already done") == 2
