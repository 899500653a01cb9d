"""The suite's statistics (mbnav.analysis.suite) on small synthetic tables whose answers are
known by construction."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from mbnav.analysis import suite as su
from mbnav.analysis.stats import wilson_interval


def _table(rates: dict[tuple[str, float], list[float]], trials: int = 10) -> pd.DataFrame:
    """Exact per-instance rates: ``rates[(model, n_kc)][i]`` = successes / trials on instance i."""
    rows = []
    for (model, n_kc), per in rates.items():
        for i, r in enumerate(per):
            k = round(r * trials)
            for t in range(trials):
                rows.append({"model": model, "encoder.n_kc": n_kc, "world.name": "w",
                             "world.seed": 100 + i, "route.name": "random",
                             "route.seed": 100 + i, "trial": t, "success": t < k})
    return pd.DataFrame(rows)


PM = ("PerfectMemory", math.nan)


def test_validity_counts_nine_of_ten_as_valid():
    df = _table({PM: [1.0, 0.9, 0.8, 0.0]})
    v = su.validity(df)
    assert v["valid"].tolist() == [True, True, False, False]
    frac = su.valid_fraction(v)
    assert frac.loc[0, "instances"] == 4 and frac.loc[0, "valid"] == 2
    assert frac.loc[0, "fraction"] == 0.5


def test_validity_needs_enough_trials_and_a_reference():
    assert not su.validity(_table({PM: [1.0]}, trials=5))["valid"].any()
    with pytest.raises(ValueError, match=r"^reference='LSH'|^reference=LSH"):
        su.validity(_table({PM: [1.0]}), reference="LSH")


def test_pooled_rate_quartiles_and_a_cluster_interval_wider_than_binomial():
    # Half the instances are easy, half impossible: 50 % pooled, but the spread is by instance.
    df = _table({("A", 1000.0): [1.0, 0.0] * 10})
    row = su.pooled(df).iloc[0]
    assert row["instances"] == 20 and row["trials"] == 200 and row["rate"] == 0.5
    assert row["q1"] == 0.0 and row["q3"] == 1.0
    lo, hi = wilson_interval(100, 200)
    assert row["low"] < 0.5 < row["high"]
    assert row["high"] - row["low"] > 1.5 * (hi - lo)      # instances are clusters


def test_pooled_interval_is_a_point_when_every_instance_agrees():
    row = su.pooled(_table({("A", 1000.0): [0.7] * 8})).iloc[0]
    assert row["low"] == pytest.approx(0.7) and row["high"] == pytest.approx(0.7)


def test_paired_counts_instances_ahead_and_behind():
    df = _table({("A", 1000.0): [1.0, 1.0, 0.5, 0.2], ("B", 1000.0): [0.5, 1.0, 1.0, 0.0]})
    out = su.paired(df, {"model": "A"}, {"model": "B"}, n_boot=500)
    assert out["instances"] == 4 and (out["ahead"], out["behind"], out["level"]) == (2, 1, 1)
    assert out["mean_difference"] == pytest.approx((0.5 + 0 - 0.5 + 0.2) / 4)
    assert out["low"] <= out["mean_difference"] <= out["high"]


def test_nkc_reaching_a_target_and_the_reference():
    df = _table({PM: [1.0] * 6, ("A", 250.0): [0.5] * 6, ("A", 1000.0): [0.9] * 6,
                 ("A", 4000.0): [1.0] * 6})
    assert su.nkc_reaching(df, "A")["n_kc"] == 1000.0
    near = su.nkc_reaching(df, "A", within=0.02)
    assert near["n_kc"] == 4000.0 and near["low"] == near["high"] == 4000.0
    never = su.nkc_reaching(_table({("A", 250.0): [0.5] * 4}), "A")
    assert never["n_kc"] == np.inf


def test_difficulty_names_the_hard_instance():
    df = _table({PM: [1.0, 0.9], ("A", 250.0): [0.9, 0.1], ("A", 4000.0): [1.0, 0.9]})
    d = su.difficulty(df).set_index("instance")
    col = "A N_KC at 90%"
    assert d[col].tolist() == [250.0, 4000.0]
    assert d["PerfectMemory rate"].tolist() == [1.0, 0.9]


def test_bad_input_is_one_line():
    df = _table({("A", 250.0): [0.5]})
    with pytest.raises(ValueError, match=r"^confidence=1\.5 is invalid"):
        su.pooled(df, confidence=1.5)
    with pytest.raises(ValueError, match=r"^model=Z is invalid"):
        su.nkc_reaching(df, "Z")
    with pytest.raises(ValueError, match=r"^threshold=0 is invalid"):
        su.validity(df, threshold=0)


def test_the_report_keeps_valid_instances_and_draws_the_suite():
    from mbnav.cli.report import suite_section

    df = _table({PM: [1.0, 1.0, 0.5], ("FlyHash κ=0.05", 250.0): [0.2, 0.6, 0.0],
                 ("FlyHash κ=0.05", 4000.0): [1.0, 0.9, 0.1]})
    df["world.name"] = "apartment_textured"
    figs, lines = suite_section(df)
    text = "\n".join(lines)
    assert "## The suite: 3 instances" in text and "keep the 2 valid instances" in text
    assert list(figs) == ["suite_success_vs_nkc.png"]
    fig = figs["suite_success_vs_nkc.png"][0]
    assert fig.axes[0].get_title() == "apartment_textured: 2 instance(s)"
    assert suite_section(df[df["world.seed"] == 100]) == ({}, [])     # one instance: no suite


def test_plot_pooled_draws_one_line_per_model_and_the_reference():
    df = _table({PM: [1.0, 1.0], ("A", 250.0): [0.5, 0.7], ("A", 1000.0): [0.9, 1.0],
                 ("B", 250.0): [0.1, 0.3], ("B", 1000.0): [0.6, 0.8]})
    ax = su.plot_pooled(df, n_boot=100).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["A", "B", "perfect memory"]
    assert list(ax.lines[0].get_ydata()) == [60.0, 95.0]
