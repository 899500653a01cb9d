"""The difficulty ladder's analysis (mbnav.analysis.ladder) on synthetic trial tables and its
experiment's composition."""

import math

import numpy as np
import pandas as pd
import pytest

from mbnav.analysis.ladder import (
    crossing,
    fifty_percent_levels,
    fifty_percent_table,
    ladder_table,
    plot_ladder,
)


def _trials(rates: dict, n: int = 20) -> pd.DataFrame:
    """Trial rows with success fraction rates[(model, n_kc, level)] (n_kc None: no N_KC)."""
    rows = []
    for (model, n_kc, level), rate in rates.items():
        k = round(rate * n)
        rows += [{"model": model, "encoder.n_kc": n_kc, "noise.image": level,
                  "success": i < k, "final_distance": 0.1 if i < k else 3.0} for i in range(n)]
    return pd.DataFrame(rows)


def test_crossing_interpolates_and_marks_the_ends():
    assert crossing([0, 64, 128], [1.0, 0.7, 0.3]) == pytest.approx(64 + 0.2 / 0.4 * 64)
    assert crossing([128, 0, 64], [0.3, 1.0, 0.7]) == pytest.approx(96.0)   # any order
    assert crossing([0, 64], [0.4, 0.2]) == -math.inf                      # already below
    assert crossing([0, 64], [1.0, 0.9]) == math.inf                       # never falls
    with pytest.raises(ValueError, match=r"^levels=\[\] is invalid"):
        crossing([], [])


def test_fifty_percent_levels_per_model_and_size():
    rates = {("LSH", 1000, 0.0): 1.0, ("LSH", 1000, 64.0): 0.5, ("LSH", 1000, 128.0): 0.0,
             ("LSH", 8000, 0.0): 1.0, ("LSH", 8000, 64.0): 0.9, ("LSH", 8000, 128.0): 0.7,
             ("perfect", None, 0.0): 1.0, ("perfect", None, 128.0): 0.0}
    levels = fifty_percent_levels(_trials(rates))
    assert levels["LSH"] == {1000: 64.0, 8000: math.inf}
    assert levels["perfect"][1000] == pytest.approx(64.0)  # no N_KC: the same curve at any size


def test_plot_ladder_draws_a_panel_per_hash_model():
    rates = {(m, n, lv): r for m in ("LSH", "FlyHash κ=0.05") for n in (250, 1000)
             for lv, r in ((0.0, 0.9), (64.0, 0.5))}
    rates[("perfect", None, 0.0)] = 1.0
    fig = plot_ladder(_trials(rates))
    axes = [ax for ax in fig.axes if ax.get_title()]
    assert sorted(ax.get_title() for ax in axes) == ["FlyHash κ=0.05", "LSH"]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]   # one legend, beside the panels
    assert labels == ["noise.image =  0", "noise.image = 64"]
    assert np.isclose(axes[0].lines[-1].get_ydata()[0], 1.0)   # perfect memory, dotted


def test_plot_ladder_names_a_missing_column():
    with pytest.raises(ValueError, match=r"^column='noise.motor' is invalid"):
        plot_ladder(_trials({("LSH", 250, 0.0): 1.0}), knob="noise.motor")


def test_ladder_table_and_fifty_percent_table():
    rates = {("LSH", 1000, 0.0): 1.0, ("LSH", 1000, 64.0): 0.5, ("LSH", 8000, 0.0): 1.0,
             ("LSH", 8000, 64.0): 0.9, ("perfect", None, 0.0): 0.4, ("perfect", None, 64.0): 0.0}
    df = _trials(rates)
    table = ladder_table(df)
    assert list(table.columns) == ["model", "encoder.n_kc", "noise.image = 0", "noise.image = 64"]
    assert table.iloc[0].tolist() == ["LSH", "1,000", "20/20 (0.10 m)", "10/20 (1.55 m)"]
    assert table.iloc[2].tolist() == ["perfect", "—", "8/20 (3.00 m)", "0/20 (3.00 m)"]
    levels = fifty_percent_table(df).set_index("model")
    assert levels.loc["LSH", "N_KC = 1,000"] == "64"
    assert levels.loc["LSH", "N_KC = 8,000"] == "above 50% up to noise.image = 64"
    assert levels.loc["perfect", "N_KC = 1,000"] == "at or below 50% from noise.image = 0"
