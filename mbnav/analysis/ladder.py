"""A difficulty ladder: success against N_KC at several levels of one knob (experiment=ladder).

The knob is a config key that makes the task harder (``noise.image`` by default, the sensor
noise in grey levels). :func:`plot_ladder` draws one panel per model, success against N_KC,
one line per level; :func:`fifty_percent_levels` gives, per model and N_KC, the level at which
success falls to 50 %, interpolated linearly between the measured levels.

>>> import pandas as pd
>>> df = pd.DataFrame({"model": ["LSH"] * 4, "encoder.n_kc": [1000] * 4,
...                    "noise.image": [0.0, 0.0, 64.0, 64.0], "success": [1, 1, 1, 0]})
>>> fifty_percent_levels(df, n_kcs=(1000,))["LSH"][1000]
64.0
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from .performance import NKC, plot_success_vs
from .stats import success_table

KNOB = "noise.image"


def _check(df: pd.DataFrame, knob: str) -> None:
    for c in ("model", knob, "success"):
        if c not in df.columns:
            raise ValueError(f"column={c!r} is invalid: must be one of {list(df.columns)}")


def crossing(levels, rates, threshold: float = 0.5) -> float:
    """The first level at which ``rates`` (ordered by ``levels``) fall to ``threshold``.

    Linear between measured levels; ``-inf`` if the first level is already at or below it, and
    ``inf`` if no level is."""
    order = np.argsort(np.asarray(levels, float))
    x, y = np.asarray(levels, float)[order], np.asarray(rates, float)[order]
    if len(x) == 0:
        raise ValueError("levels=[] is invalid: must hold at least one level")
    if y[0] <= threshold:
        return -math.inf
    for i in range(1, len(x)):
        if y[i] <= threshold:
            return float(x[i - 1] + (y[i - 1] - threshold) / (y[i - 1] - y[i]) * (x[i] - x[i - 1]))
    return math.inf


def fifty_percent_levels(df: pd.DataFrame, knob: str = KNOB,
                         n_kcs=(1000, 8000)) -> dict[str, dict[int, float]]:
    """{model: {N_KC: level at which success falls to 50 %}} (see :func:`crossing`)."""
    _check(df, knob)
    table = success_table(df, ["model", NKC, knob])
    out: dict[str, dict[int, float]] = {}
    for model, t in table.groupby("model", sort=True):
        out[model] = {}
        for n in n_kcs:
            rows = t[t[NKC] == n] if t[NKC].notna().any() else t
            if len(rows):
                out[model][int(n)] = crossing(rows[knob], rows["rate"])
    return out


def plot_ladder(df: pd.DataFrame, knob: str = KNOB, unit: str = "grey levels") -> Figure:
    """One panel per model: success against N_KC, a line per level of ``knob``; perfect memory
    (no N_KC) as dashed lines in every panel."""
    _check(df, knob)
    models = sorted(m for m in df["model"].unique() if df.loc[df["model"] == m, NKC].notna().any())
    flat = df[df[NKC].isna()] if NKC in df.columns else df.iloc[:0]
    fig = Figure(figsize=(3.2 * max(1, len(models)), 3.6))
    axes = fig.subplots(1, max(1, len(models)), sharey=True, squeeze=False)[0]
    levels = sorted(df[knob].unique())
    width = max(len(f"{v:g}") for v in levels)
    for ax, model in zip(axes, models, strict=False):
        part = df[df["model"] == model].copy()
        part["level"] = [f"{knob} = {v:>{width}g}" for v in part[knob]]  # sorts by value
        plot_success_vs(part, hue="level", ax=ax)
        sizes = sorted(part[NKC].dropna().unique())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks([float(v) for v in sizes], [f"{int(v):,}" for v in sizes], fontsize=7)
        for i, level in enumerate(levels):
            pm = flat[flat[knob] == level]
            if len(pm):
                r = success_table(pm, [knob]).iloc[0]
                ax.axhline(r["rate"], ls=":", color=f"C{i}", lw=1)
        ax.set_title(model, fontsize=9)
        ax.set_xlabel("N_KC")
        ax.legend(fontsize=6)
    fig.suptitle(f"success against N_KC at each {knob} ({unit}); dotted: perfect memory",
                 fontsize=9)
    fig.tight_layout()
    return fig
