"""run(cfg) end to end on a short route, and the README's command as a real subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from mbnav.analysis import load_results
from mbnav.experiment import CONF_DIR, run

SMALL = ["route=living", "encoder.n_kc=300", "trials=2"]


def make(overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=list(overrides))


def test_smoke_run_writes_every_result_file(tmp_path):
    cfg = make([*SMALL, f"cache_dir={tmp_path / 'cache'}"])
    out = run(cfg, tmp_path / "run")
    run_dir = tmp_path / "run"
    assert out["run_dir"] == run_dir and len(out["rows"]) == 2
    for name in ("trials/000000.json", "trials/000000.npz", "trials/000001.json",
                 "trials/000001.npz", "trials.csv", "training.npz", "world.json",
                 "summary.json", "trajectories.png", "final_positions.png"):
        assert (run_dir / name).is_file(), name
    assert not list((run_dir / "trials").glob(".*tmp"))      # no temporary files left

    df = pd.read_csv(run_dir / "trials.csv")
    assert list(df["trial"]) == [0, 1]
    for col in ("encoder._target_", "encoder.n_kc", "encoder.kappa", "encoder.seed",
                "readout._target_", "steering.alpha", "trial.v_test", "world.seed", "seed",
                "final_distance", "success", "mean_deviation", "time_per_step_s",
                "memory_bits", "entropy_bound_bits"):
        assert col in df.columns, col
    assert list(df["encoder.seed"]) == [cfg.seed, cfg.seed + 1]   # its own W per trial
    assert (df["encoder.n_kc"] == 300).all() and (df["encoder.n_pn"] == 726).all()
    from mbnav.nav import get_route  # v_train null: the route's own speed; v_test = 0.4 v_train
    assert np.allclose(df["trial.v_train"], get_route(cfg.route.name).speed())
    assert np.allclose(df["trial.v_test"], 0.4 * df["trial.v_train"])

    a0, a1 = (np.load(run_dir / f"trials/00000{i}.npz") for i in (0, 1))
    assert set(a0.files) >= {"t", "x", "y", "theta", "v", "omega", "d_left", "d_right"}
    assert not np.allclose(a0["x"][:5], a1["x"][:5])            # start noise differs per trial

    world = json.loads((run_dir / "world.json").read_text())
    assert world["route"]["name"] == "living" and len(world["route"]["end"]) == 2
    summary = json.loads((run_dir / "summary.json").read_text())
    lo, hi = summary["success_ci95"]
    assert summary["n_trials"] == 2 and 0 <= lo <= summary["success_rate"] <= hi <= 1
    assert summary["memory_bits"] > 0 and summary["mean_time_per_step_s"] > 0
    assert len(load_results(run_dir)) == 2


def test_same_seed_same_trial(tmp_path):
    cfg = make([*SMALL, "trials=1", "figures=false", f"cache_dir={tmp_path / 'cache'}"])
    a = run(cfg, tmp_path / "a")["rows"][0]
    b = run(cfg, tmp_path / "b")["rows"][0]
    assert a["final_distance"] == b["final_distance"]


def _cli(args, cwd, timeout=300):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("HYDRA_FULL_ERROR", None)
    return subprocess.run([sys.executable, "-m", "mbnav.run", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _check_main_command(tmp_path, extra):
    p = _cli(["encoder=flyhash", *extra], cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    run_dir = tmp_path / "outputs" / "runs" / "encoder=flyhash"   # overrides in the folder name
    df = pd.read_csv(run_dir / "trials.csv")
    assert (run_dir / ".hydra" / "config.yaml").is_file()
    assert "trials" in p.stderr                                    # the tqdm bar
    log = (run_dir / "run.log").read_text()                         # the table, logged too
    for text in ("success rate", "95% Wilson interval", "median final distance",
                 "mean deviation", "bits measured", "entropy bound", "time per step"):
        assert text in p.stdout, text
        assert text in log, text
    return df


def test_readme_command_fast_variant(tmp_path):
    """``python -m mbnav.run encoder=flyhash`` with trials=2, from a fresh folder."""
    df = _check_main_command(tmp_path, ["trials=2"])
    assert len(df) == 2 and (df["encoder._target_"] == "mbnav.models.FlyHash").all()


@pytest.mark.slow
def test_readme_command(tmp_path):
    """The README's main command exactly, with its defaults (about a minute)."""
    df = _check_main_command(tmp_path, [])
    assert len(df) == make([]).trials
