"""A suite of two instances end to end: ``-m experiment=suite_quick`` narrowed to two world
seeds of the apartment, then the suite's statistics on the folders it wrote."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mbnav.analysis import load_results, trial_arrays
from mbnav.analysis import suite as su

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_two_instance_suite_end_to_end(tmp_path):
    out = tmp_path / "suite"
    cmd = [sys.executable, "-m", "mbnav.run", "-m", "experiment=suite_quick",
           "world=apartment_textured", "world.seed=100,101", "encoder.n_kc=1000", "trials=2",
           "trial.duration=8", "figures=false", f"hydra.sweep.dir={out}"]
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=1500)
    assert p.returncode == 0, p.stderr[-3000:]
    df = load_results(out)
    # 2 instances x (perfect, FlyHash, LSH, scanning MBON), 2 trials each
    assert len(df) == 2 * 4 * 2
    assert (df["route.name"] == "random").all()
    assert (df["route.seed"] == df["world.seed"]).all()          # the split ties them
    assert df.groupby("world.seed")["route_length"].nunique().eq(1).all()
    lengths = df.groupby("world.seed")["route_length"].first()
    assert lengths.between(3.0, 8.0).all() and lengths.nunique() == 2    # two routes
    # paired across models: trial i of every cell on one instance starts from the same pose
    for seed, g in df.groupby("world.seed"):
        for trial, h in g.groupby("trial"):
            arrays = [trial_arrays(r["run_dir"], int(r["trial"])) for _, r in h.iterrows()]
            starts = [np.array([a["x"][0], a["y"][0], a["theta"][0]]) for a in arrays]
            assert all(np.array_equal(starts[0], s) for s in starts[1:]), (seed, trial)
    valid = su.validity(df, min_trials=2)
    assert len(valid) == 2 and set(valid["world"]) == {"apartment_textured"}
    pooled = su.pooled(df, n_boot=200)
    assert len(pooled) == 4 and (pooled["instances"] == 2).all()
    assert (pooled["trials"] == 4).all()
    assert ((pooled["low"] <= pooled["rate"]) & (pooled["rate"] <= pooled["high"])).all()
    report = subprocess.run([sys.executable, "-m", "mbnav.report", str(out), "--no-capacity"],
                            cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert report.returncode == 0, report.stderr[-3000:]
    page = (out / "report" / "summary.md").read_text()
    assert "## The suite: 2 instances" in page and "pooled over instances" in page
    # one N_KC here, so no curve against N_KC (drawn in tests/app/test_suite_analysis.py)
    assert not (out / "report" / "suite_success_vs_nkc.png").exists()
