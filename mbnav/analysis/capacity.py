"""MBON capacity, the reading side: the formula's false-familiar rate and the figure of a table.

:func:`predicted_false_familiar` is formula (1) of :mod:`mbnav.measure.capacity`,
P(novelty = 0) = (1 − κ (1 − κ)^m)^{N_KC} (``mbnav.theory.p_err``). The measured rates (route
views, random images, random k-subsets) come from :func:`mbnav.measure.capacity.capacity_table`,
which builds the models; :func:`plot_false_familiar` draws such a table and builds nothing.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mbnav import theory


def predicted_false_familiar(n_kc: int, kappa: float, m: int) -> float:
    """Formula (1), P(novelty = 0) for an independent query after m independent stored views.

    This is ``mbnav.theory.p_err`` (the one implementation of the formula)."""
    return theory.p_err(m, n_kc, kappa)


SERIES = {  # column: (legend text, line style, marker)
    "predicted": ("formula (1), independent bits", "-", None),
    "predicted_fixed_k": ("formula, exactly k active", "--", None),
    "control": ("measured: random k-subsets", "none", "x"),
    "random_views": ("measured: random images", "none", "^"),
    "random": ("measured: route stored, random images queried", "none", "s"),
    "route": ("measured: held-out route views", "none", "o"),
}


def plot_false_familiar(table: pd.DataFrame):
    """Predicted (lines) and measured (markers) false-familiar rate against N_KC, one panel per κ.

    Each series is a line labelled with its ``SERIES`` legend text; y on a symlog axis (0 shown).
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    kappas = sorted(table["kappa"].unique())
    fig = Figure(figsize=(4.6 * len(kappas) + 2.6, 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(kappas), sharey=True))
    for ax, kappa in zip(axes, kappas, strict=True):
        t = table[table["kappa"] == kappa].sort_values("n_kc")
        for i, (col, (text, ls, marker)) in enumerate(SERIES.items()):
            ax.plot(t["n_kc"], t[col], color=f"C{i}", ls=ls, marker=marker, label=text)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks(t["n_kc"].to_numpy(), [str(n) for n in t["n_kc"]])
        ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_ylim(-1e-4, 1.3)
        ax.set_xlabel("$N_{KC}$")
        ax.set_title(f"κ = {kappa:g}, m = {int(t['m'].iloc[0])} stored route views")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("false-familiar rate P(novelty = 0)")
    axes[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                    frameon=False)
    return fig
