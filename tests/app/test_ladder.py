"""The difficulty ladder's analysis (mbnav.analysis.ladder) on synthetic trial tables and its
experiment's composition."""

import math

import numpy as np
import pandas as pd
import pytest

from mbnav.analysis.ladder import crossing, fifty_percent_levels, plot_ladder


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
    labels = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert labels == ["noise.image =  0", "noise.image = 64"]
    assert np.isclose(axes[0].lines[-1].get_ydata()[0], 1.0)   # perfect memory, dotted


def test_plot_ladder_names_a_missing_column():
    with pytest.raises(ValueError, match=r"^column='noise.motor' is invalid"):
        plot_ladder(_trials({("LSH", 250, 0.0): 1.0}), knob="noise.motor")
