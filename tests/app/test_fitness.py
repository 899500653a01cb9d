"""World fitness check: diagnostic scores, tables, and a real small run (1 seed, 1 route)."""

import math
import re

import numpy as np
import pandas as pd
import pytest

from mbnav import fitness as F
from mbnav.cli.fitness import main

OFFSETS = np.arange(-90, 91, 15)


def test_familiarity_scores_sharp_minimum_at_zero():
    nov = np.abs(OFFSETS)[None, :].astype(float) + 1.0  # V shape, min 1 at 0, far mean ≥ 46
    err, depth = F.familiarity_scores(OFFSETS, nov)
    far = np.abs(OFFSETS) >= 45
    assert err == 0.0
    assert depth == pytest.approx((nov[0, far].mean() - 1.0) / nov[0, far].mean())


def test_familiarity_scores_misplaced_and_flat_minimum():
    nov = np.vstack([np.abs(OFFSETS - 30.0), np.abs(OFFSETS + 60.0)]) + 1.0
    err, _ = F.familiarity_scores(OFFSETS, nov)
    assert err == 45.0  # median of 30 and 60
    flat = np.ones((2, len(OFFSETS)))
    assert F.familiarity_scores(OFFSETS, flat)[1] == 0.0  # no dip at the route heading


def test_signal_score_counts_restoring_turns():
    off = np.array([-30, -15, 0, 15, 30])
    restoring = np.sign(off)[None, :] * 0.4  # signal has the offset's sign: turns back
    assert F.signal_score(off, restoring) == 1.0
    assert F.signal_score(off, -restoring) == 0.0
    assert F.signal_score(off, np.array([[0.1, -0.1, 0.0, 0.2, -0.3]])) == 0.5


def test_signal_slope_is_least_squares_through_origin():
    off = np.arange(-30, 31, 5)
    sig = 0.8 * np.radians(off)[None, :]  # exactly linear, slope 0.8 / rad
    assert F.signal_slope(off, sig) == pytest.approx(0.8)
    sig_far = sig + np.where(np.abs(off) > 20, 5.0, 0.0)  # beyond ±20° is ignored
    assert F.signal_slope(off, sig_far) == pytest.approx(0.8)


def test_turn_gain_ratio_on_turns_only():
    needed = np.array([0.0, 0.0, 0.2, 0.2, -0.1, 0.0])
    assert F.turn_gain(needed, 0.5 * needed + np.array([9, -9, 0, 0, 0, 9.0])) == pytest.approx(0.5)
    assert math.isnan(F.turn_gain(np.zeros(4), np.ones(4)))


def test_pose_indices_avoid_route_ends():
    idx = F.pose_indices(24, 3)
    assert len(idx) == 3 and idx.min() > 0 and idx.max() < 23


def test_familiarity_poses_lie_between_stored_views():
    from mbnav.nav import Training, get_route

    t = np.arange(0, 12.01, 0.1)
    path = np.stack([t, 0.4 * t, np.zeros_like(t), np.zeros_like(t)], axis=1)  # 0.4 m/s east
    snaps = path[::5, 1:4]
    tr = Training(get_route("paper"), np.zeros((len(snaps), 726), np.uint8), snaps, path)
    poses = F.between_snapshots(tr, 3, control_dt=0.1, snapshot_interval=0.5)
    gaps = np.abs(poses[:, None, 0] - snaps[None, :, 0]).min(axis=1)
    assert poses.shape == (3, 3) and np.allclose(gaps, 0.08)  # 0.2 s after a view, 0.3 s before


def test_summary_applies_targets():
    cells = pd.DataFrame(columns=F.CELL_COLUMNS, data=[
        {"world_seed": 0, "route": "r", "controller": c, "trials": 10, "successes": k,
         "success_rate": k / 10, "median_final_distance": 0.5, "median_mean_deviation": 0.1,
         "median_coverage": 0.9,
         "collisions": 0, "within_1m": k / 10,
         "first_contacts": "sofa×2, bed×1" if k < 10 else "", "rf_error_deg": 0.0, "rf_depth": 0.5,
         "rf_restoring": 1.0, "rf_slope": 1.0, "turn_gain": 1.0,
         "route_length": 4.0, "seconds": 1.0}
        for c, k in zip(F.CONTROLLERS, (10, 9, 8, 2, 8), strict=True)])
    s = F.summary_table(cells).set_index("controller")
    assert s.loc["pm_euclidean", "meets_target"] == "yes"  # 100 % >= 95 %
    assert s.loc["pm_cosine", "meets_target"] == "NO"  # 80 % < 90 %
    assert s.loc["blind", "meets_target"] == "NO"  # 20 % > 10 %
    assert s.loc["flyhash", "meets_target"] == "yes"  # 80 % >= 80 %
    assert s.loc["pm_l1", "meets_target"] == ""  # no target
    assert s.loc["pm_cosine", "ci_low"] < 0.8 < s.loc["pm_cosine", "ci_high"]
    assert ["pm_cosine", "8/10 = 80%"] == _md_cells(F.format_summary(s.reset_index()))[3][:2]
    assert s.loc["pm_l1", "first_contacts"] == "sofa×2, bed×1"
    assert F.merge_counts(["sofa×2, bed×1", "bed×3", ""]) == "bed×4, sofa×2"


def _md_cells(text: str) -> list[list[str]]:
    """The cells of a Markdown table, row by row (header first, the |---| line dropped)."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in text.splitlines()]
    assert set("".join(rows[1])) <= set("-: "), rows[1]
    return [rows[0], *rows[2:]]


# What the tables printed before they were made with DataFrame.to_markdown (hand-written
# f-strings), for _grid_cells(): the same cells, number for number.
OLD_GRID = """| seed | route | pm_euclidean | pm_l1 | pm_cosine | blind | flyhash |
|---|---|---|---|---|---|---|
| 0 | paper | 10/10 (0.60 m) | 9/10 (0.59 m) | 8/10 (0.58 m) | 2/10 (0.52 m) | 8/10 (0.58 m) |
| 0 | planned3 | 10/10 (0.60 m) | 9/10 (0.59 m) | 8/10 (0.58 m) | 2/10 (0.52 m) | 8/10 (0.58 m) |
| 1 | paper | 10/10 (0.60 m) | 9/10 (0.59 m) | 8/10 (0.58 m) | 2/10 (0.52 m) | 8/10 (0.58 m) |
| 1 | planned3 | 10/10 (0.60 m) | 9/10 (0.59 m) | 8/10 (0.58 m) | 2/10 (0.52 m) | 8/10 (0.58 m) |"""
OLD_SUMMARY = """| controller | success | 95% CI | < 1 m | median final dist (m) | coverage | \
collided | cells 100% | rf error (deg) | rf depth | rf restoring | rf slope | turn gain | target | \
pass | first contacts |
|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|
| pm_euclidean | 40/40 = 100% | 91%–100% | 100% | 0.60 | 0.80 | 0% | 4/4 | 2 | 0.50 | 1.00 | \
1.23 | 0.88 | >= 95% | yes |  |
| pm_l1 | 36/40 = 90% | 77%–96% | 90% | 0.59 | 0.81 | 10% | 0/4 | 2 | 0.50 | 1.00 | 1.23 | \
0.88 |  |  | sofa×8, bed×4 |
| pm_cosine | 32/40 = 80% | 65%–90% | 80% | 0.58 | 0.82 | 20% | 0/4 | 2 | 0.50 | 1.00 | 1.23 | \
0.88 | >= 90% | NO | sofa×8, bed×4 |
| blind | 8/40 = 20% | 10%–35% | 20% | 0.52 | 0.88 | 80% | 0/4 | 2 | 0.50 | 1.00 | 1.23 | nan | \
<= 10% | NO | sofa×8, bed×4 |
| flyhash | 32/40 = 80% | 65%–90% | 80% | 0.58 | 0.82 | 20% | 0/4 | 2 | 0.50 | 1.00 | 1.23 | \
0.88 | >= 80% | yes | sofa×8, bed×4 |"""


def _grid_cells() -> pd.DataFrame:
    """2 seeds × 2 routes × 5 controllers with distinct numbers, a NaN turn gain for blind."""
    return pd.DataFrame(columns=F.CELL_COLUMNS, data=[
        {"world_seed": s, "route": r, "controller": c, "trials": 10, "successes": k,
         "success_rate": k / 10, "median_final_distance": 0.5 + 0.01 * k,
         "median_mean_deviation": 0.1, "median_coverage": 0.9 - 0.01 * k,
         "collisions": 10 - k, "within_1m": k / 10,
         "first_contacts": "sofa×2, bed×1" if k < 10 else "", "rf_error_deg": 5.0 * s,
         "rf_depth": 0.5, "rf_restoring": 1.0, "rf_slope": 1.234,
         "turn_gain": 0.876 if c != "blind" else math.nan, "route_length": 4.0, "seconds": 1.0}
        for s in (0, 1) for r in ("paper", "planned3")
        for c, k in zip(F.CONTROLLERS, (10, 9, 8, 2, 8), strict=True)])


def test_markdown_tables_keep_every_number():
    """DataFrame.to_markdown gives the same cells as the hand-written tables did, and a valid
    GitHub table: one header, one |---| line, as many columns in every row."""
    cells = _grid_cells()
    for new, old in ((F.format_cells(cells), OLD_GRID),
                     (F.format_summary(F.summary_table(cells)), OLD_SUMMARY)):
        assert _md_cells(new) == _md_cells(old)
        widths = {len(line) for line in new.splitlines()}
        assert len(widths) == 1                        # aligned: every line as long
    assert len(_md_cells(F.format_summary(F.summary_table(cells.iloc[:0])))) == 1


@pytest.mark.parametrize("kw, name", [({"trials": 0}, "trials"), ({"workers": 0}, "workers"),
                                      ({"world_seeds": []}, "world_seeds"),
                                      ({"controllers": ["pm_foo"]}, "controllers"),
                                      ({"out": "/etc/passwd/x"}, "out")])
def test_fitness_bad_arguments(kw, name):
    args = {"world_seeds": [0], "routes": ["paper"], "trials": 1, **kw}
    with pytest.raises(ValueError, match=rf"^{name}=.* invalid"):
        F.fitness(args.pop("world_seeds"), args.pop("routes"), args.pop("trials"), **args)


def test_fitness_small_grid_runs_and_returns_expected_columns(tmp_path):
    """A real run: 1 world seed × 1 route × 2 trials, short trials, small FlyHash."""
    cells = F.fitness([0], ["paper"], trials=2, duration=4.0, n_kc=2000, familiarity_poses=1,
                      offsets_deg=(-60, -30, 0, 30, 60), n_views=2, workers=1, out=tmp_path,
                      verbose=False)
    assert list(cells.columns) == F.CELL_COLUMNS
    assert list(cells.controller) == list(F.CONTROLLERS)
    assert (cells.trials == 2).all() and cells.success_rate.between(0, 1).all()
    assert (cells.median_final_distance >= 0).all() and (cells.route_length > 1).all()
    assert cells.rf_error_deg.isin([0, 30, 60]).all()
    trials = pd.read_csv(tmp_path / "trials.csv")
    assert len(trials) == 2 * len(F.CONTROLLERS)
    for kind in ("views", "familiarity", "trajectories", "steering"):
        assert (tmp_path / f"{kind}_s0_paper.png").stat().st_size > 1000
    assert "pm_euclidean" in (tmp_path / "summary.md").read_text()
    # trials differ through the start-pose noise: trial 0 and 1 of a controller start apart
    blind = trials[trials.controller == "blind"]
    assert not math.isclose(*blind.final_distance.tolist(), abs_tol=1e-9)


@pytest.mark.parametrize("world", ["apartment", "apartment_textured"])
def test_fitness_controller_subset(tmp_path, world):
    """Any world by name, the flat one too (its config keeps no texture keys of the default)."""
    cells = F.fitness([1], ["paper"], trials=1, duration=2.0, familiarity_poses=1,
                      offsets_deg=(-30, 0, 30), n_views=1, workers=1, verbose=False,
                      controllers=("pm_cosine", "blind"), out=tmp_path, world=world)
    assert list(cells.controller) == ["pm_cosine", "blind"]
    assert cells.rf_restoring.between(0, 1).all()
    assert (tmp_path / "trajectories_s1_paper.png").exists()


@pytest.mark.parametrize("route, words", [
    ("nowhere", r"^python -m mbnav.fitness: error: --routes=nowhere is invalid: must be a scripted "
     r"route \("),
    ("0,0;9,9", r"--routes=0,0;9,9 is invalid: waypoints\[1\]=\(9, 9\): outside the world")])
def test_cli_bad_route_is_one_line_error(route, words, capsys):
    with pytest.raises(SystemExit) as e:
        main(["--world-seeds", "0", "--routes", route, "--trials", "1"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(words, err[0])


SHORT = ["0.3,-1.3;0.3,-0.3"]        # 1 m north in the living room: a second of training
QUICK = dict(trials=1, duration=2.0, familiarity_poses=0, n_views=1, workers=1, verbose=False,
             controllers=("pm_euclidean", "blind"))


def test_fitness_folder_resumes_only_the_missing_cells(tmp_path):
    """A rerun reads the finished cells (one file each) and computes only the others; a cell
    lost to an interrupt (its file missing, a dead writer's temporary beside it) is recomputed
    exactly as it was; no temporary is left behind."""
    first = F.fitness([0], SHORT, out=tmp_path, **QUICK)
    s0 = tmp_path / "cells" / "s0_planned2.pkl"
    stamp = s0.stat().st_mtime_ns
    both = F.fitness([0, 1], SHORT, out=tmp_path, **QUICK)
    assert s0.stat().st_mtime_ns == stamp                   # read, not written again
    pd.testing.assert_frame_equal(both.iloc[:2].reset_index(drop=True), first)  # seconds too
    full = _trials_text(tmp_path)
    assert len(pd.read_csv(tmp_path / "trials.csv")) == 4

    s1 = tmp_path / "cells" / "s1_planned2.pkl"
    s1.unlink()                                             # as if killed while computing it
    stale = tmp_path / "cells" / ".s1_planned2.pkl.999999999.x1.tmp"
    stale.write_bytes(b"half a pickle")
    (tmp_path / "trials.csv").unlink()
    again = F.fitness([0, 1], SHORT, out=tmp_path, **QUICK)
    assert s0.stat().st_mtime_ns == stamp and s1.is_file() and not stale.exists()
    assert _trials_text(tmp_path) == full                   # the same trials, bit for bit
    cols = [c for c in F.CELL_COLUMNS if c != "seconds"]
    pd.testing.assert_frame_equal(again[cols], both[cols])
    assert not list(tmp_path.rglob("*.tmp"))                # every file written whole


def _trials_text(folder) -> list[list[str]]:
    """trials.csv as text, cell by cell, without its one timing column (time_per_step_s)."""
    t = pd.read_csv(folder / "trials.csv", dtype=str, keep_default_na=False)
    return t.drop(columns="time_per_step_s").values.tolist()


def test_fitness_folder_of_other_parameters_is_refused(tmp_path, capsys):
    """A folder holds one check's parameters: another is refused in one line, before any cell
    runs (Python: out=...; the command: --out=...)."""
    F.fitness([0], SHORT, out=tmp_path, **QUICK)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(ValueError, match=r"^out=.* is invalid: must be a new folder or one of "
                       r"this check's parameters \(it holds trials=1, this check has trials=2\)"):
        F.fitness([0], SHORT, out=tmp_path, **{**QUICK, "trials": 2})
    with pytest.raises(SystemExit) as e:
        main(["--world-seeds", "0", "--routes", SHORT[0], "--trials", "1", "--out",
              str(tmp_path), "--controllers", "blind"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"python -m mbnav.fitness: error: --out={tmp_path}"
                                               " is invalid: must be a new folder")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


@pytest.mark.slow
def test_killed_check_resumes_from_its_finished_cells(tmp_path, capsys):
    """SIGKILL the command once its first cell is on disk: the rerun reads that cell and
    computes only the second."""
    import os
    import signal
    import subprocess
    import sys
    import time

    argv = ["--world-seeds", "0", "1", "--routes", SHORT[0], "--trials", "1", "--controllers",
            "pm_euclidean", "blind", "--familiarity-poses", "0", "--workers", "1",
            "--out", str(tmp_path)]
    p = subprocess.Popen([sys.executable, "-m", "mbnav.fitness", *argv],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    s0, s1 = (tmp_path / "cells" / f"s{s}_planned2.pkl" for s in (0, 1))
    end = time.monotonic() + 300
    while not s0.exists() and p.poll() is None and time.monotonic() < end:
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    assert s0.is_file() and not s1.exists(), p.stderr.read()
    stamp = s0.stat().st_mtime_ns
    cells = main(argv)
    assert "1 cells computed" in capsys.readouterr().out
    assert s0.stat().st_mtime_ns == stamp and s1.is_file()
    assert list(cells.world_seed) == [0, 0, 1, 1]
    assert not list(tmp_path.rglob("*.tmp"))
