"""RunFolder on its own: the names of a run folder's files, writing and reading them back,
listing the trials, and temporary files of an unfinished write left out of everything."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from mbnav.analysis import load_results, load_summary, load_training, load_world, trial_arrays
from mbnav.run_folder import RUN_FILES, RunFolder, trial_stem


def test_every_name_of_a_run_folder(tmp_path):
    f = RunFolder(tmp_path)
    got = {
        "trials": f.trials_dir, "table": f.table, "summary": f.summary, "config": f.config,
        "world": f.world, "training": f.training, "lock": f.lock_file, "previous": f.previous,
    }
    assert {k: p.relative_to(tmp_path).as_posix() for k, p in got.items()} == {
        "trials": "trials", "table": "trials.csv", "summary": "summary.json",
        "config": "config.json", "world": "world.json", "training": "training.npz",
        "lock": ".lock", "previous": "previous"}
    assert [p.name for p in f.figures] == ["trajectories.png", "final_positions.png"]
    assert [p.relative_to(tmp_path).as_posix() for p in f.trial_paths(7)] == [
        "trials/000007.json", "trials/000007.npz"]
    assert f.replay_file(12).relative_to(tmp_path).as_posix() == "replay/000012.mp4"
    assert trial_stem(123456) == "123456" and trial_stem(np.int64(3)) == "000003"
    assert set(RUN_FILES) >= {"trials", "trials.csv", "summary.json", "config.json",
                              "world.json", "training.npz", "replay"}


def test_what_is_written_reads_back_here_and_through_the_analysis(tmp_path):
    f = RunFolder(tmp_path)
    assert not f.is_run() and f.read_summary() == {} and f.read_config() is None
    world = {"bounds": [0.0, 1.0, 0.0, 2.0], "route": {"name": "r", "start": [0.1, 0.2, 0.0]}}
    f.write_world(world)
    path = np.array([[0.0, 0.1, 0.2, 0.3], [0.1, 0.4, 0.5, 0.6]])
    views = np.arange(2 * 726, dtype=np.uint8).reshape(2, 726)
    f.write_training(path, path[:, 1:], views)
    f.write_config({"seed": 3, "encoder.seed": 3, "trials": 2, "encoder.n_kc": 50})
    store = f.trials()
    rows = []
    for i in (1, 0):
        arrays = {"t": np.arange(3.0), "x": np.arange(3.0) + i, "y": np.zeros(3),
                  "theta": np.zeros(3), "v": np.ones(2), "omega": np.zeros(2),
                  "d_left": np.ones(2), "d_right": np.ones(2)}
        row = {"seed": 3, "encoder.n_kc": 50, "success": bool(i), "final_distance": 0.5 + i}
        store.write(i, row, arrays)
        rows.append({"trial": i, **row})
    f.write_table(rows)
    f.write_summary({"n_trials": 2, "successes": 1})

    assert f.is_run() and RunFolder.find(tmp_path.parent) >= {tmp_path}
    assert f.read_world() == world == load_world(tmp_path)
    training = f.read_training()
    assert set(training) == {"path", "t", "x", "y", "theta", "snapshot_poses", "views"}
    assert np.array_equal(training["x"], path[:, 1]) and training["views"].dtype == np.uint8
    assert np.array_equal(load_training(tmp_path)["views"], views)
    assert f.read_config() == {"seed": 3, "encoder.n_kc": 50}       # trial-defining only
    assert f.read_summary() == {"n_trials": 2, "successes": 1} == load_summary(tmp_path)
    assert np.array_equal(f.read_trial_arrays(1)["x"], np.arange(3.0) + 1)
    assert np.array_equal(trial_arrays(tmp_path, 1)["x"], f.read_trial_arrays(1)["x"])
    assert store.load(0) == rows[1]                                   # trial 0
    table = pd.read_csv(f.table)
    assert list(table["trial"]) == [0, 1]                            # sorted by trial
    assert list(load_results(tmp_path)["final_distance"]) == [0.5, 1.5]
    assert json.loads(f.world.read_text()) == world                  # plain JSON on disk


def test_listing_trials_and_a_half_written_file_left_out(tmp_path):
    sweep = tmp_path / "sweep"
    runs = [RunFolder(sweep / str(k)) for k in range(2)]
    for k, f in enumerate(runs):
        for i in range(k + 2):
            f.trials().write(i, {"success": True, "final_distance": 0.0}, {"x": np.zeros(2)})
    f = runs[0]
    (f.trials_dir / "notes.txt").write_text("not a trial")
    half = f.trials_dir / f".000002.json.{os.getpid()}.abcd0123.tmp"   # a writer at work
    half.write_text('{"trial": 2, "succ')
    assert f.trials_on_disk() == [0, 1] and f.count_saved() == 2
    assert [p.name for p in f.row_files()] == ["000000.json", "000001.json"]
    assert RunFolder(sweep).count_saved(below=True) == 5
    assert len(load_results(sweep)) == 5 and len(load_results(f.path)) == 2
    assert f.trials().done(lambda i: {}, 3).keys() == {0, 1}
    assert half.exists()                                # a live writer's file is left alone


def test_corrupt_trial_files_are_not_done(tmp_path, caplog):
    store = RunFolder(tmp_path).trials()
    store.write(0, {"success": True, "final_distance": 0.0}, {"x": np.zeros(2)})
    js, npz = store.paths(0)
    npz.write_bytes(npz.read_bytes()[:20])
    assert store.load(0) is None
    assert "trial 0 will be recomputed" in caplog.text
    with pytest.raises(RuntimeError, match="final_distance=nan is not finite"):
        store.write(1, {"success": True, "final_distance": float("nan")}, {"x": np.zeros(2)})
    assert not store.paths(1)[0].exists()


def test_the_run_folder_and_the_readers_import_no_torch_and_no_pybullet():
    code = ("import sys, mbnav.run_folder, mbnav.analysis.load, mbnav.analysis.pack; "
            "print(sorted({'torch', 'pybullet', 'hydra'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
