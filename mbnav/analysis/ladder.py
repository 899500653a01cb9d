"""A difficulty ladder: success against N_KC at several levels of one knob (experiment=ladder).

The knob is a config key that makes the task harder (``noise.image`` by default, the sensor
noise in grey levels). :func:`plot_ladder` draws one panel per model, success against N_KC,
one line per level; :func:`fifty_percent_levels` gives, per model and N_KC, the level at which
success falls to 50 %, interpolated linearly between the measured levels.
:func:`ladder_table` and :func:`fifty_percent_table` are the two tables of the ladder's results
page (``python -m mbnav.report`` writes them for any sweep that varies the knob).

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

from mbnav.config import fail, invalid

from .performance import NKC, figure_legend, plot_success_vs
from .stats import success_table

KNOB = "noise.image"


def _check(df: pd.DataFrame, knob: str) -> None:
    for c in ("model", knob, "success"):
        if c not in df.columns:
            raise fail("column", c, f"one of {list(df.columns)}")


def crossing(levels, rates, threshold: float = 0.5) -> float:
    """The first level at which ``rates`` (ordered by ``levels``) fall to ``threshold``.

    Linear between measured levels; ``-inf`` if the first level is already at or below it, and
    ``inf`` if no level is."""
    order = np.argsort(np.asarray(levels, float))
    x, y = np.asarray(levels, float)[order], np.asarray(rates, float)[order]
    if len(x) == 0:
        raise invalid("levels", [], "must hold at least one level")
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


def ladder_table(df: pd.DataFrame, knob: str = KNOB) -> pd.DataFrame:
    """One row per model and N_KC, one column per level of ``knob``: "successes/n (median final
    distance m)", as the ladder's results page shows it. Perfect memory (no N_KC) has "—"."""
    _check(df, knob)
    table = success_table(df, ["model", NKC, knob])
    rows = []
    for (model, n_kc), t in table.groupby(["model", NKC], dropna=False, sort=True):
        row = {"model": model, NKC: "—" if pd.isna(n_kc) else f"{int(n_kc):,}"}
        for _, r in t.sort_values(knob).iterrows():
            cell = f"{r['successes']}/{r['n']}"
            if "median_final_distance" in r:
                cell += f" ({r['median_final_distance']:.2f} m)"
            row[f"{knob} = {r[knob]:g}"] = cell
        rows.append(row)
    return pd.DataFrame(rows)


def fifty_percent_table(df: pd.DataFrame, knob: str = KNOB, n_kcs=None) -> pd.DataFrame:
    """:func:`fifty_percent_levels` as a table, one row per model and one column per N_KC (every
    N_KC in ``df`` by default). Cells: the level, "at or below 50% from <knob> = <first level>"
    (``-inf``) or "above 50% up to <knob> = <last level>" (``inf``)."""
    _check(df, knob)
    if n_kcs is None:
        n_kcs = sorted(int(v) for v in df[NKC].dropna().unique()) if NKC in df else []
    first, last = (f"{v:g}" for v in (df[knob].min(), df[knob].max()))

    def cell(v: float) -> str:
        if v == -math.inf:
            return f"at or below 50% from {knob} = {first}"
        if v == math.inf:
            return f"above 50% up to {knob} = {last}"
        return f"{v:.0f}"

    levels = fifty_percent_levels(df, knob, n_kcs)
    return pd.DataFrame([{"model": m, **{f"N_KC = {n:,}": cell(v) for n, v in by.items()}}
                         for m, by in levels.items()])


def plot_ladder(df: pd.DataFrame, knob: str = KNOB, unit: str = "grey levels") -> Figure:
    """One panel per model: success against N_KC, a line per level of ``knob``; perfect memory
    (no N_KC) as dashed lines in every panel."""
    _check(df, knob)
    models = sorted(m for m in df["model"].unique() if df.loc[df["model"] == m, NKC].notna().any())
    flat = df[df[NKC].isna()] if NKC in df.columns else df.iloc[:0]
    fig = Figure(figsize=(3.2 * max(1, len(models)) + 1.6, 3.6), layout="constrained")
    axes = fig.subplots(1, max(1, len(models)), sharey=True, squeeze=False)[0]
    levels = sorted(df[knob].unique())
    width = max(len(f"{v:g}") for v in levels)
    for ax, model in zip(axes, models, strict=False):
        part = df[df["model"] == model].copy()
        part["level"] = [f"{knob} = {v:>{width}g}" for v in part[knob]]  # sorts by value
        plot_success_vs(part, hue="level", ax=ax, legend=False)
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
        if ax is not axes[0]:
            ax.set_ylabel("")             # the panels share their y axis
    figure_legend(fig, axes)
    fig.suptitle(f"success against N_KC at each {knob} ({unit}); dotted: perfect memory",
                 fontsize=9)
    return fig
