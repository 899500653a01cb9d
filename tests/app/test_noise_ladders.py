"""Noise ladders (mbnav.analysis.noise): the tables on a small table built by hand, whose
numbers can be checked by counting, and (slow) one tiny ladder run for real and reported."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mbnav.analysis import noise as nz

ROOT = Path(__file__).resolve().parents[2]


def _cell(model, n_kc, wheel, light, successes, n=10):
    ok = [True] * successes + [False] * (n - successes)
    return pd.DataFrame({"model": model, "encoder.n_kc": n_kc, "noise.wheel": wheel,
                         "noise.light_angle": light, "noise.start_pose": 0.05,
                         "noise.motor": 0.02, "trial": range(n), "success": ok,
                         "final_distance": [0.1 if s else 4.0 for s in ok]})


@pytest.fixture
def table():
    nan = float("nan")
    cells = [
        # perfect memory: baseline 10/10, wheel 1 -> 10, 2 -> 4, 4 -> 0; light 90 -> 2
        ("PerfectMemory", nan, 0.0, 0.0, 10), ("PerfectMemory", nan, 1.0, 0.0, 10),
        ("PerfectMemory", nan, 2.0, 0.0, 4), ("PerfectMemory", nan, 4.0, 0.0, 0),
        ("PerfectMemory", nan, 0.0, 90.0, 2),
        # FlyHash at 8000: baseline 8/10, wheel 1 -> 8, 2 -> 8, 4 -> 6; light 90 -> 8
        ("FlyHash κ=0.05", 8000.0, 0.0, 0.0, 8), ("FlyHash κ=0.05", 8000.0, 1.0, 0.0, 8),
        ("FlyHash κ=0.05", 8000.0, 2.0, 0.0, 8), ("FlyHash κ=0.05", 8000.0, 4.0, 0.0, 6),
        ("FlyHash κ=0.05", 8000.0, 0.0, 90.0, 8),
    ]
    return pd.concat([_cell(*c) for c in cells], ignore_index=True)


FH = "FlyHash κ=0.05, N_KC=8,000"


def test_knobs_are_the_varied_noise_columns(table):
    assert nz.knobs(table) == ["noise.wheel", "noise.light_angle"]   # not start_pose, motor
    assert nz.family_of("noise.wheel") == "physical"
    assert nz.family_of("noise.light_angle") == "visual"
    assert nz.none_value([0.0, 1.0, 1.0]) == 0.0 and nz.none_value([2.0, 3.0, 3.0]) == 3.0


def test_ladder_rows_share_the_baseline(table):
    wheel = nz.ladder_rows(table, "noise.wheel")
    assert sorted(wheel["level"].unique()) == [0.0, 1.0, 2.0, 4.0]
    assert (wheel["noise.light_angle"] == 0).all()        # the light cells are not in it
    light = nz.ladder_rows(table, "noise.light_angle")
    assert sorted(light["level"].unique()) == [0.0, 90.0]
    assert len(light) == 2 * 2 * 10                        # baseline + 90 deg, two models
    assert len(nz.baseline(table)) == 2 * 10


def test_success_by_level_and_wilson(table):
    t = nz.success_by_level(table, "noise.wheel")
    pm = t[t["label"] == "PerfectMemory"].set_index("level")
    assert pm["successes"].tolist() == [10, 10, 4, 0] and (pm["n"] == 10).all()
    assert pm.loc[2.0, "low"] == pytest.approx(0.1682, abs=1e-4)   # Wilson 4/10
    assert pm.loc[2.0, "high"] == pytest.approx(0.6873, abs=1e-4)
    cells = nz.level_table(table, "noise.wheel").set_index("model")
    assert cells.loc["PerfectMemory", "noise.wheel = 2"] == "4/10 (17–69%)"
    assert cells.loc[FH, "noise.wheel = 4"] == "6/10 (31–83%)"


def test_degradation_area_and_crossings(table):
    d = nz.degradation(table, "noise.wheel").set_index("model")
    # PM: rates 1, 1, 0.4, 0 at 0, 1, 2, 4: area (1 + 0.7 + 0.4) / 4 = 0.525
    assert d.loc["PerfectMemory", "auc"] == pytest.approx(0.525)
    assert d.loc["PerfectMemory", "relative_auc"] == pytest.approx(0.525)
    # falls to 90 % between 1 (1.0) and 2 (0.4): 1 + 0.1/0.6; to 50 % at 1 + 0.5/0.6
    assert d.loc["PerfectMemory", "at_90"] == pytest.approx(1 + 0.1 / 0.6)
    assert d.loc["PerfectMemory", "at_50"] == pytest.approx(1 + 0.5 / 0.6)
    # FlyHash: 0.8, 0.8, 0.8, 0.6: (0.8 + 0.8 + 1.4) / 4 = 0.75; below 90 % from the start,
    # never at 50 %
    assert d.loc[FH, "auc"] == pytest.approx(0.75)
    assert d.loc[FH, "relative_auc"] == pytest.approx(0.75 / 0.8)
    assert d.loc[FH, "at_90"] == -math.inf and d.loc[FH, "at_50"] == math.inf
    text = nz.degradation_table(table, "noise.wheel")
    assert text["model"].tolist() == [FH, "PerfectMemory"]        # best area first
    assert text.iloc[0]["noise.wheel at 50%"] == "beyond 4 (never)"
    assert text.iloc[0]["noise.wheel at 90%"] == "at 0 (from none)"


def test_paired_by_start_counts_pairs(table):
    p = nz.paired_by_start(table, "noise.wheel")
    assert set(p["model"]) == {FH}
    at = p.set_index("level")
    # at wheel 0: PM 10/10, FH trials 0-7 succeed: 8 both, 2 only PM
    assert at.loc["0", ["pairs", "both", "only_model", "only_reference", "neither"]].tolist() \
        == [10, 8, 0, 2, 0]
    # at wheel 4: PM none, FH trials 0-5: 6 only FH
    assert at.loc["4", "only_model"] == 6 and at.loc["4", "only_reference"] == 0
    assert at.loc["4", "p"] == pytest.approx(2 * 0.5 ** 6)
    # pooled: only FH 6 (level 4) + 4 (level 2: FH 8, PM 4); only PM 2 + 2 (level 0, 1)
    assert at.loc["all", "only_model"] == 10 and at.loc["all", "only_reference"] == 4
    assert at.loc["all", "pairs"] == 40
    assert nz.paired_by_start(table[table["model"] != "PerfectMemory"], "noise.wheel") is None


def test_figure_one_panel_per_knob(table):
    fig = nz.plot_noise_ladder(table)
    axes = fig.axes
    assert len(axes) == 2
    lines = {ln.get_gid(): ln for ln in axes[0].get_lines() if ln.get_gid()}
    assert set(lines) == {"PerfectMemory", FH}
    np.testing.assert_allclose(lines["PerfectMemory"].get_ydata(), [1.0, 1.0, 0.4, 0.0])
    np.testing.assert_allclose(lines[FH].get_xdata(), [0.0, 1.0, 2.0, 4.0])
    assert axes[0].get_xlabel() == "noise.wheel (rad/s)"


def test_section_and_bad_input(table):
    figs, lines = nz.noise_section(table)
    assert set(figs) == {"noise_physical.png", "noise_visual.png"}
    text = "\n".join(lines)
    assert "### noise.wheel" in text and "### noise.light_angle" in text
    assert "4/10 (17–69%)" in text
    assert nz.noise_section(table.drop(columns=["noise.wheel", "noise.light_angle"])) == ({}, [])
    with pytest.raises(ValueError, match=r"column=.*is invalid: must be one of"):
        nz.ladder_rows(table.drop(columns="success"), "noise.wheel")
    with pytest.raises(ValueError, match=r"knob_list=\[\] is invalid"):
        nz.plot_noise_ladder(table, [])


def test_start_pose_spread():
    poses = pd.DataFrame({"run_dir": ["a", "b", "a", "b"], "trial": [0, 0, 1, 1],
                          "x0": [0.0, 0.0, 1.0, 1.0], "y0": [0.0, 0.0, 2.0, 2.5],
                          "theta0": [0.1, 0.1, 0.0, 0.0]})
    assert nz.start_pose_spread(poses) == pytest.approx(0.5)


@pytest.mark.slow
def test_tiny_ladder_runs_and_reports(tmp_path):
    """Two models, one knob at two levels, two trials each, then mbnav.report on the sweep."""
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "mbnav.run", "-m", "experiment=noise_physical", "trials=2",
           "figures=false", f"hydra.sweep.dir={sweep}", "hydra/launcher=basic",
           "hydra.sweeper.grids=[{encoder:perfect,noise.wheel:[0.0,8.0]},"
           "{encoder:flyhash,encoder.kappa:0.05,encoder.n_kc:1000,noise.wheel:[0.0,8.0]}]"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, timeout=600)
    from mbnav import analysis as an

    df = an.load_results(sweep)
    assert len(df) == 8 and nz.knobs(df) == ["noise.wheel"]
    poses = nz.start_poses(sorted(df["run_dir"].unique()))
    assert nz.start_pose_spread(poses) == 0.0      # trial i starts alike in every cell
    out = tmp_path / "report"
    subprocess.run([sys.executable, "-m", "mbnav.report", str(sweep), "--out", str(out),
                    "--no-capacity"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    page = (out / "summary.md").read_text()
    assert "## Noise ladders" in page and "### noise.wheel" in page
    assert (out / "noise_physical.png").stat().st_size > 0


def test_a_ladder_below_none_is_ordered_by_distance():
    cells = [_cell("PerfectMemory", float("nan"), 0.0, 0.0, 10)]
    for level, k in ((-0.1, 10), (-0.25, 5), (-0.5, 0)):
        c = _cell("PerfectMemory", float("nan"), 0.0, 0.0, k)
        cells.append(c.assign(**{"noise.ambient": level}))
    df = pd.concat(cells, ignore_index=True).fillna({"noise.ambient": 0.0})
    t = nz.success_by_level(df, "noise.ambient")
    assert t["level"].tolist() == [0.0, -0.1, -0.25, -0.5]
    d = nz.degradation(df, "noise.ambient").iloc[0]
    # rates 1, 1, 0.5, 0 at distances 0, 0.1, 0.25, 0.5: (0.1 + 0.1125 + 0.0625) / 0.5
    assert d["auc"] == pytest.approx(0.55)
    assert d["at_50"] == pytest.approx(0.25)
    text = nz.degradation_table(df, "noise.ambient").iloc[0]
    assert text["noise.ambient at 50%"] == "-0.25"
    assert list(nz.level_table(df, "noise.ambient").columns)[1:] == [
        "noise.ambient = 0", "noise.ambient = -0.1", "noise.ambient = -0.25",
        "noise.ambient = -0.5"]


def test_degradation_leaves_out_a_model_short_of_levels(table):
    short = table[~((table["model"] == "PerfectMemory") & (table["noise.wheel"] == 4.0))]
    assert nz.degradation(short, "noise.wheel")["model"].tolist() == [FH]
    d = nz.degradation(short, "noise.wheel", complete=False).set_index("model")
    assert d.loc["PerfectMemory", "levels"] == 3
    assert "PerfectMemory" not in nz.degradation_table(short, "noise.wheel")["model"].tolist()


def test_level_table_columns_follow_the_levels_when_a_model_lacks_one(table):
    short = table[~((table["model"] != "PerfectMemory") & (table["noise.wheel"] == 1.0))]
    cols = list(nz.level_table(short, "noise.wheel").columns)
    assert cols == ["model", "noise.wheel = 0", "noise.wheel = 1", "noise.wheel = 2",
                    "noise.wheel = 4"]
