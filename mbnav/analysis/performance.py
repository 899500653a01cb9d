"""Success rate against model size (the paper's Fig. 4A and 4B; the MBON comparison).

Sizes per stored item, in bits (the paper's Table 1 conventions: 1 bit per binary KC, 8 bits
per greyscale pixel):

    measured      b = N_KC                 (binary hash)        b = 8·N_PN  (perfect memory)
    entropy bound b = N_KC·H(κ),  H(κ) = −κ log2 κ − (1 − κ) log2(1 − κ)

The entropy bound is Shannon's lower limit for a lossless code of a hash whose bits are
independent with P(1) = κ (Eq. "entropy" in the paper): 0.2864·N_KC at κ = 0.05, 0.4690·N_KC
at κ = 0.1, N_KC at κ = 0.5 (and for LSH).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from mbnav.config import fail, invalid
from mbnav.theory import entropy

from .stats import success_table
from .trajectories import where_label

N_PN_DEFAULT = 726
NKC = "encoder.n_kc"


#: H(κ) in bits; 0 at κ ∈ {0, 1}; ValueError outside [0, 1] (:func:`mbnav.theory.entropy`).
binary_entropy = entropy


def _kappa(row: pd.Series) -> float:
    k = row.get("encoder.kappa")
    if k is not None and not pd.isna(k):
        return float(k)
    return 0.5  # LSH: sign of a Gaussian projection, P(1) = 1/2


def add_item_bits(df: pd.DataFrame, n_pn: int = N_PN_DEFAULT) -> pd.DataFrame:
    """Add ``item_bits`` (measured size of one stored item) and ``item_entropy_bits`` (bound).

    Hash models (a finite ``encoder.n_kc``): N_KC and N_KC·H(κ). Perfect memory (no N_KC):
    8·N_PN for both (the paper plots raw pixels; ``encoder.n_pn`` is used when present).
    """
    df = df.copy()
    item, bound = [], []
    for _, row in df.iterrows():
        nkc = row.get(NKC)
        if nkc is None or pd.isna(nkc):
            npn = row.get("encoder.n_pn")
            b = 8.0 * (n_pn if npn is None or pd.isna(npn) else float(npn))
            item.append(b)
            bound.append(b)
        else:
            item.append(float(nkc))
            bound.append(float(nkc) * binary_entropy(_kappa(row)))
    df["item_bits"], df["item_entropy_bits"] = item, bound
    return df


def _curve(ax, t: pd.DataFrame, x: str, label: str, **kw):
    t = t.sort_values(x)
    xs, rate = t[x].to_numpy(float), t["rate"].to_numpy(float)
    yerr = np.vstack([rate - t["low"].to_numpy(float), t["high"].to_numpy(float) - rate])
    cont = ax.errorbar(xs, rate, yerr=yerr, marker="o", ms=4, capsize=3, label=label, **kw)
    cont.lines[0].set_gid(label)
    return cont


def legend_outside(ax, fontsize: int = 7, **kw):
    """The axes' legend to the right of its axes, outside the data (a constrained-layout figure
    makes room for it); None if nothing is labelled."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    return ax.legend(handles, labels, fontsize=fontsize, loc="upper left",
                     bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False, **kw)


def plot_success_vs(df: pd.DataFrame, x: str = NKC, hue: str = "model", logx: bool = True,
                    xlabel: str | None = None, ax=None, flat_missing_x: bool = True,
                    linestyle: str = "-", legend: bool = True) -> Figure:
    """Success rate (Wilson 95 % bars) against column ``x``, one line per value of ``hue``.

    Groups with no ``x`` at all (perfect memory has no N_KC) are drawn as a horizontal
    line with a shaded interval when ``flat_missing_x`` (their artists carry ``gid=<label>``).
    Each curve is an errorbar container whose line has ``label=<hue value>``. ``legend``: the
    legend to the right of the axes, outside the data (:func:`legend_outside`).
    """
    for c in (x, hue):
        if c not in df.columns:
            raise fail("column", c, f"one of {list(df.columns)}")
    fig = ax.figure if ax is not None else Figure(figsize=(7.5, 4), layout="constrained")
    ax = ax if ax is not None else fig.subplots()
    table = success_table(df, [hue, x])
    for name, t in table.groupby(hue, sort=True, dropna=False):
        has_x = t[x].notna()
        if has_x.any():
            _curve(ax, t[has_x], x, str(name), linestyle=linestyle)
        elif flat_missing_x:
            r = t.iloc[0]
            missing = "N_KC" if x == NKC else x
            line = ax.axhline(r["rate"], ls="--", color="k", lw=1, label=f"{name} (no {missing})",
                              gid=str(name))
            ax.axhspan(r["low"], r["high"], color=line.get_color(), alpha=0.1, gid=str(name))
    if logx:
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())   # minor labels overlap on short spans
    ax.set_xlabel(xlabel or x)
    ax.set_ylabel("success rate (95% Wilson interval)")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3, which="both")
    if legend:
        legend_outside(ax)
    return fig


def plot_success_vs_nkc(df: pd.DataFrame, hue: str = "model") -> Figure:
    """Fig. 4A: success rate against N_KC (log axis), one curve per encoder."""
    fig = plot_success_vs(df, x=NKC, hue=hue, xlabel="$N_{KC}$ (hash length)")
    ax = fig.axes[0]
    where = where_label(df)
    ax.set_title("route following success vs $N_{KC}$" + (f" — {where}" if where else ""),
                 fontsize=10)
    _nkc_ticks(ax, sorted(df[NKC].dropna().unique()) if NKC in df.columns else [], 7)
    return fig


def _nkc_ticks(ax, values, fontsize: int) -> None:
    """One labelled tick per N_KC value (none: matplotlib's log ticks stay)."""
    if values:
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks([float(v) for v in values], [f"{int(v):,}" for v in values],
                      fontsize=fontsize)


def plot_success_vs_nkc_by_world(results: dict[str, pd.DataFrame], hue: str = "model") -> Figure:
    """Fig. 4A for several worlds side by side, with the same axes: ``results`` maps a panel
    title (a world and route) to its trials; every panel shows the same N_KC ticks."""
    if not results:
        raise invalid("results", results, "must name at least one world's trials")
    values = sorted({float(v) for df in results.values() if NKC in df.columns
                     for v in df[NKC].dropna().unique()})
    fig = Figure(figsize=(5.0 * len(results) + 1.8, 4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(results), sharex=True, sharey=True))
    for ax, (title, df) in zip(axes, results.items(), strict=True):
        plot_success_vs(df, x=NKC, hue=hue, ax=ax, xlabel="$N_{KC}$ (hash length)",
                        legend=False)
        ax.set_title(title, fontsize=10)
        _nkc_ticks(ax, values, 6)
    figure_legend(fig, axes)
    return fig


def figure_legend(fig: Figure, axes) -> None:
    """One legend for every panel's labels (first seen first), right of the panels."""
    seen = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside right upper", fontsize=7,
                   frameon=False)


def plot_success_vs_item_bits(df: pd.DataFrame, hue: str = "model") -> Figure:
    """Fig. 4B: success against bits per stored item — measured (solid) and entropy bound (dashed).

    Left panel: measured size (N_KC bits per hash, 8·N_PN per raw view); right panel: the
    entropy bound N_KC·H(κ). Perfect memory is one point at 8·N_PN = 5808 bits in both.
    """
    d = add_item_bits(df)
    fig = Figure(figsize=(12, 4), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, col, title in ((axes[0], "item_bits", "measured: bits per stored item"),
                           (axes[1], "item_entropy_bits", "entropy bound $N_{KC} H(\\kappa)$")):
        plot_success_vs(d, x=col, hue=hue, ax=ax, xlabel=f"{title}", legend=False)
        ax.set_title(title)
    figure_legend(fig, axes)
    where = where_label(df)
    if where:
        fig.suptitle(f"success vs bits per stored item — {where}", fontsize=10)
    return fig


INFOMAX = "InfoMax"
RATE = "readout.learning_rate"


def label_infomax(df: pd.DataFrame, column: str = "memory_bits") -> pd.DataFrame:
    """InfoMax trials' ``model`` as "InfoMax on pixels" (encoder=perfect; other encoders keep
    their name: "FlyHash κ=0.1 + InfoMax"), one curve over its N_H; where one such curve holds
    several learning rates at one ``column`` value, every one of its points is labelled with
    its rate too (", η = 0.0625"), so that no point pools two rates. Other rows are unchanged."""
    if "readout" not in df.columns or not df["readout"].eq(INFOMAX).any():
        return df
    d = df.copy()
    rows = d["readout"].eq(INFOMAX)
    names = d.loc[rows, "model"].replace({f"PerfectMemory + {INFOMAX}": f"{INFOMAX} on pixels"})
    d.loc[rows, "model"] = names
    if RATE in d.columns:
        for name in names.unique():
            this = rows & d["model"].eq(name)
            if d[this].groupby(column)[RATE].nunique().max() > 1:
                d.loc[this, "model"] = [f"{name}, η = {float(r):g}" for r in d.loc[this, RATE]]
    return d


def memory_bits_frame(grid: pd.DataFrame, mbon: pd.DataFrame | None = None,
                      infomax: pd.DataFrame | None = None) -> pd.DataFrame:
    """The trials of the figure of success against memory bits, from up to three sweeps (each a
    :func:`mbnav.analysis.load_results` table): every trial of ``grid`` (the paper's grid:
    FlyHash, LSH, perfect memory), only the MBON readouts' trials of ``mbon`` (its stored-memory
    cells repeat the grid's) and only the InfoMax trials of ``infomax``; column ``sweep`` says
    which (grid, mbon, infomax). Every table needs ``readout``; a table without a trial of the
    kind it is taken for is refused."""
    parts = [grid.assign(sweep="grid")]
    for name, d, keep in (("mbon", mbon, lambda r: r.str.contains("MBON", na=False)),
                          ("infomax", infomax, lambda r: r.eq(INFOMAX))):
        if d is None:
            continue
        if "readout" not in d.columns or not keep(d["readout"]).any():
            raise fail(name, f"({len(d)} trials)", f"a table with {name} readout trials",
                       as_typed=True)
        parts.append(d[keep(d["readout"])].assign(sweep=name))
    return pd.concat(parts, ignore_index=True)


def plot_success_vs_memory(df: pd.DataFrame, hue: str = "model",
                           column: str = "memory_bits") -> Figure:
    """Success against the total memory the readout holds (``memory_bits`` column, log axis).
    InfoMax trials are one curve over N_H (:func:`label_infomax`)."""
    if hue == "model" and "model" in df.columns:
        df = label_infomax(df, column)
    fig = plot_success_vs(df, x=column, hue=hue, xlabel="total memory (bits)")
    where = where_label(df)
    fig.axes[0].set_title("route following success vs total memory"
                          + (f" — {where}" if where else ""), fontsize=10)
    return fig


N_STORED_COLUMNS = ("n_learned", "n_views", "n_stored", "memory_items")


def add_memory_bits(df: pd.DataFrame, n_stored_default: int = 25) -> pd.DataFrame:
    """Ensure a ``memory_bits`` column: total bits the readout holds after training.

    Uses the recorded ``memory_bits`` where present. Otherwise (older runs) it follows the
    paper's Table 1 conventions: stored memory = m · (bits per item) with m from the first of
    ``n_learned``/``n_views``/``n_stored`` present (else ``n_stored_default``, the paper's 25);
    MBON = N_KC bits (weights are 1 or 0 at learning rate 1) or 64·N_KC for other learning rates.
    """
    d = add_item_bits(df)
    if "memory_bits" in d.columns and d["memory_bits"].notna().all():
        return d
    m_col = next((c for c in N_STORED_COLUMNS if c in d.columns), None)
    est = []
    for _, row in d.iterrows():
        if row.get("readout") == "MBON":
            lr = row.get("readout.learning_rate", 1.0)
            per = 1 if lr is None or pd.isna(lr) or float(lr) >= 1.0 else 64
            est.append(per * float(row.get(NKC, row["item_bits"])))
        else:
            m = row[m_col] if m_col is not None and not pd.isna(row[m_col]) else n_stored_default
            est.append(float(m) * row["item_bits"])
    est = pd.Series(est, index=d.index)
    d["memory_bits"] = d["memory_bits"].fillna(est) if "memory_bits" in d.columns else est
    return d
