"""The controls experiment (conf/experiment/controls.yaml) for real: perfect memory, blind and a
memory of another route (``route.train_name``) on world seed 0, one full-length trial each."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from mbnav.analysis import load_results
from mbnav.experiment import CONF_DIR, run


def test_controls_experiment_bounds_route_following(tmp_path):
    sweep = tmp_path / "sweep"
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    p = subprocess.run([sys.executable, "-m", "mbnav.run", "-m", "experiment=controls",
                        "world.seed=0", "trials=1", "figures=false", "hydra/launcher=basic",
                        f"cache_dir={tmp_path / 'cache'}", f"hydra.sweep.dir={sweep}"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    runs = {"perfect": sweep / "world.seed=0", "blind": sweep / "steering.alpha=0.0,world.seed=0",
            "other": sweep / "route.train_name=kitchen_bedroom,world.seed=0"}
    rows = {k: pd.read_csv(d / "trials.csv").iloc[0] for k, d in runs.items()}
    assert rows["perfect"]["success"] and rows["perfect"]["final_distance"] < 0.5
    assert not rows["blind"]["success"] and not rows["other"]["success"]
    assert rows["other"]["route.train_name"] == "kitchen_bedroom"
    assert rows["other"]["route.name"] == "paper"
    train = {k: np.load(d / "training.npz") for k, d in runs.items()}
    # the other-route robot drives and is scored on the paper route, with another route's views
    assert np.array_equal(train["other"]["path"], train["perfect"]["path"])
    assert train["other"]["views"].shape != train["perfect"]["views"].shape or \
        not np.array_equal(train["other"]["views"], train["perfect"]["views"])
    assert len(load_results(sweep)) == 3
    assert "3 configurations, 3 trials in" in p.stdout     # the sweep's table tells them apart


def test_train_name_must_be_a_route(tmp_path):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=["encoder=perfect", "trials=1",
                                            "route.train_name=nowhere", "cache_dir=null"])
    with pytest.raises(ValueError, match=r"^route.train_name='nowhere' is invalid: must be null"):
        run(cfg, run_dir=tmp_path)


@pytest.mark.slow
def test_train_name_takes_a_planned_route(tmp_path):
    """The control on the tussock world: trials of tussock_east with tussock_north's views."""
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=[
            "encoder=perfect", "trials=1", "world=tussocks", "route=tussock_east",
            "route.train_name=tussock_north", "figures=false", f"cache_dir={tmp_path / 'c'}"])
    out = run(cfg, run_dir=tmp_path / "run")
    row = out["rows"][0]
    assert row["route.train_name"] == "tussock_north" and row["route.name"] == "tussock_east"
    assert not row["success"]
    views = np.load(tmp_path / "run" / "training.npz")["views"]
    assert len(views) == 53   # tussock_north's 53 views (tussock_east has 52)


def test_diagnose_perfect_memory_steers_back(tmp_path, capsys):
    from mbnav.cli.diagnose import main

    table = main(["--models", "encoder=perfect", "--every", "12", "--out", str(tmp_path)])
    row = table.splitlines()[2].split("|")
    assert row[1].strip() == "encoder=perfect"
    assert float(row[2]) < 0 < float(row[3]) and row[4].strip() == "100%"
    assert (tmp_path / "familiarity_encoder=perfect.png").is_file()
    with pytest.raises(SystemExit) as exc:   # bad input: one line, exit status 2
        main(["--models", "encoder=perfect", "--every", "0"])
    assert exc.value.code == 2
    assert "--every=0 is invalid" in capsys.readouterr().err
