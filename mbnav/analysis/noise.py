"""Noise ladders: success against the level of one noise knob, per model (experiment=noise_*).

A noise ladder sweeps each knob of a family (physical: the wheels; visual: the test scene
against the training one; neural: the PNs and KCs) from none upwards, one knob at a time, with
the other knobs of the family at none. The baseline cell (every knob at none) is run once per
model and is level 0 of every knob's ladder. :func:`knobs` finds the knobs a table varies,
:func:`ladder_rows` the rows of one knob's ladder (the baseline and the knob's own cells).

* :func:`success_by_level` / :func:`level_table`: successes with 95 % Wilson intervals per
  model and level;
* :func:`paired_by_start`: each model against a reference (perfect memory) at each level, pair
  by pair by trial index — trial i of every cell starts from the same pose — with McNemar's
  exact p (:func:`mbnav.analysis.stats.paired_success`), and pooled over the ladder's levels;
* :func:`degradation`: per model, the area under success against level (levels scaled to
  [0, 1], so 1 = always succeeds over the whole ladder), that area over the baseline rate, and
  the levels where success first falls to 90 % and to 50 % (linear between the measured
  levels, :func:`mbnav.analysis.ladder.crossing`);
* :func:`plot_noise_ladder`: one panel per knob, success against level, one line per model;
* :func:`noise_section`: the figure and the tables as markdown lines, for ``mbnav.report``.

A model is labelled by its ``model`` column and its N_KC when it has one
(``FlyHash κ=0.05, N_KC=8,000``); perfect memory and InfoMax on pixels have no N_KC.

>>> import pandas as pd
>>> df = pd.DataFrame({"model": ["PerfectMemory"] * 4, "encoder.n_kc": [float("nan")] * 4,
...                    "noise.wheel": [0.0, 0.0, 1.0, 1.0], "trial": [0, 1, 0, 1],
...                    "success": [True, True, True, False]})
>>> knobs(df)
['noise.wheel']
>>> float(degradation(df, "noise.wheel").iloc[0]["auc"])
0.75
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from mbnav.config import fail

from .ladder import crossing
from .stats import mcnemar_exact, paired_success, success_table
from .summary import to_markdown

NKC = "encoder.n_kc"
LABEL = "label"
REFERENCE = "PerfectMemory"

# knob: (family, unit, what it is physically)
KNOBS: dict[str, tuple[str, str, str]] = {
    "noise.wheel": ("physical", "rad/s", "additive Gaussian noise on each wheel's speed, each "
                    "control period"),
    "noise.wheel_gain": ("physical", "fraction", "multiplicative noise on each wheel's speed "
                         "(sd of the gain), each control period"),
    "noise.wheel_bias": ("physical", "fraction", "a fixed left/right difference in wheel speed "
                         "for the whole trial: left x (1 − b/2), right x (1 + b/2) (unequal "
                         "wheels, a soft tyre)"),
    "noise.motor": ("physical", "rad/s", "additive noise on the commanded turn rate"),
    "noise.light_angle": ("visual", "deg", "the light rotated about the vertical at test "
                          "against training (a different time of day)"),
    "noise.ambient": ("visual", "added to the ambient coefficient 0.85", "the ambient light "
                      "changed at test (brighter or darker shadows)"),
    "noise.camera_height": ("visual", "m", "the camera higher at test than in training"),
    "noise.image": ("visual", "grey levels", "pixel noise on each render"),
    "noise.pn": ("neural", "grey levels", "Gaussian noise on each PN (grey pixel) of a test "
                 "view, before the projection"),
    "noise.kc_swap": ("neural", "fraction", "a fraction of the k-WTA winners swapped for "
                      "losers"),
}
FAMILIES = ("physical", "visual", "neural")
# start-pose noise is drawn per trial, not a ladder's knob
NOT_KNOBS = {"noise.start_pose", "noise.start_heading", "noise.seed"}


def _need(df: pd.DataFrame, *cols: str) -> None:
    for c in cols:
        if c not in df.columns:
            raise fail("column", c, f"one of {list(df.columns)}")


def with_label(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with a ``label`` column: the model, and its N_KC where it has one."""
    _need(df, "model")
    df = df.copy()
    if NKC in df.columns:
        n = df[NKC]
        df[LABEL] = [m if pd.isna(k) else f"{m}, N_KC={int(k):,}" for m, k in zip(df["model"], n,
                                                                                   strict=True)]
    else:
        df[LABEL] = df["model"].astype(str)
    return df


def none_value(values) -> float:
    """A knob's "none" level: 0 where the table holds 0, else its most common value."""
    v = pd.Series(values, dtype=float).dropna()
    if v.empty:
        raise fail("values", list(values), "at least one number")
    return 0.0 if (v == 0).any() else float(v.mode().iloc[0])


def knobs(df: pd.DataFrame) -> list[str]:
    """The ``noise.*`` columns of ``df`` that take two or more values (start-pose noise aside),
    in the order of :data:`KNOBS`, then any others by name."""
    cols = [c for c in df.columns if c.startswith("noise.") and c not in NOT_KNOBS]
    varied = [c for c in cols if pd.to_numeric(df[c], errors="coerce").nunique() >= 2]
    order = {k: i for i, k in enumerate(KNOBS)}
    return sorted(varied, key=lambda c: (order.get(c, len(order)), c))


def baseline(df: pd.DataFrame, among: list[str] | None = None) -> pd.DataFrame:
    """The rows of ``df`` with every knob of ``among`` (default: :func:`knobs`) at none."""
    among = knobs(df) if among is None else among
    keep = np.ones(len(df), bool)
    for k in among:
        keep &= pd.to_numeric(df[k], errors="coerce").to_numpy(float) == none_value(df[k])
    return df[keep]


def ladder_rows(df: pd.DataFrame, knob: str, among: list[str] | None = None) -> pd.DataFrame:
    """One knob's ladder: the rows whose other knobs (of ``among``, default :func:`knobs`) are
    at none, with a float ``level`` column (the knob's value) and a ``label`` column."""
    _need(df, knob, "model", "success")
    among = knobs(df) if among is None else among
    others = [k for k in among if k != knob]
    rows = baseline(df, others).copy()
    rows["level"] = pd.to_numeric(rows[knob], errors="coerce").astype(float)
    rows["distance"] = (rows["level"] - none_value(df[knob])).abs()
    return with_label(rows)


def success_by_level(df: pd.DataFrame, knob: str, among: list[str] | None = None) -> pd.DataFrame:
    """One row per model label and level: n, successes, rate, Wilson low/high, median final
    distance (:func:`mbnav.analysis.stats.success_table`), and ``distance``, the level's
    distance from none: a ladder runs from none outwards, so a signed knob run below none
    (a darker scene, ``noise.ambient`` < 0) is ordered by it."""
    t = success_table(ladder_rows(df, knob, among), [LABEL, "distance", "level"])
    return t.sort_values([LABEL, "distance"], kind="stable").reset_index(drop=True)


def level_table(df: pd.DataFrame, knob: str, among: list[str] | None = None) -> pd.DataFrame:
    """One row per model, one column per level: "successes/n (low–high %)"."""
    t = success_by_level(df, knob, among)
    rows = []
    for label, g in t.groupby(LABEL, sort=True):
        row = {"model": label}
        for _, r in g.iterrows():
            row[f"{knob} = {r['level']:g}"] = (f"{r['successes']}/{r['n']} "
                                              f"({100 * r['low']:.0f}–{100 * r['high']:.0f}%)")
        rows.append(row)
    levels = t.drop_duplicates("level").sort_values(["distance", "level"])["level"]
    return pd.DataFrame(rows, columns=["model", *(f"{knob} = {v:g}" for v in levels)])


def paired_by_start(df: pd.DataFrame, knob: str, reference: str = REFERENCE,
                    among: list[str] | None = None) -> pd.DataFrame | None:
    """Each model label against ``reference`` (a label) at each level of ``knob``, paired by
    trial index (the start pose), and pooled over the levels (``level`` = "all": the pairs of
    every level together, McNemar on their discordant pairs). Columns: model, level, pairs,
    both, only_model, only_reference, neither, p. None if ``reference`` is not in the ladder."""
    rows = ladder_rows(df, knob, among)
    _need(rows, "trial")
    if reference not in set(rows[LABEL]):
        return None
    out = []
    for label in sorted(set(rows[LABEL]) - {reference}):
        total = dict(pairs=0, both=0, only_model=0, only_reference=0, neither=0)
        for level in sorted(rows["level"].unique(), key=lambda v: abs(v - none_value(df[knob]))):
            at = rows[rows["level"] == level]
            if not ((at[LABEL] == label).any() and (at[LABEL] == reference).any()):
                continue
            r = paired_success(at, label, reference, model=LABEL)
            cell = dict(pairs=r["pairs"], both=r["both"], only_model=r["only_a"],
                        only_reference=r["only_b"], neither=r["neither"])
            out.append({"model": label, "level": f"{level:g}", **cell, "p": r["p"]})
            total = {k: total[k] + cell[k] for k in total}
        if total["pairs"]:
            out.append({"model": label, "level": "all", **total,
                        "p": mcnemar_exact(total["only_model"], total["only_reference"])})
    return pd.DataFrame(out) if out else None


def _crossing_text(v: float, first: float, last: float, sign: float = 1.0) -> str:
    """A crossing distance ``v`` as a level: ``first`` (none) if already there, "beyond
    ``last``" if never; ``sign`` -1 for a ladder run below none."""
    if v == -math.inf:
        return f"at {first:g} (from none)"
    if v == math.inf:
        return f"beyond {last:g} (never)"
    return f"{sign * v:.3g}"


def degradation(df: pd.DataFrame, knob: str, among: list[str] | None = None,
                complete: bool = True) -> pd.DataFrame:
    """Per model label over ``knob``'s ladder: ``baseline`` (success at the lowest level),
    ``auc`` (area under success against the distance from none, scaled to [0, 1]; with one
    level, its rate), ``relative_auc`` (auc / baseline; NaN at a baseline of 0), and ``at_90``
    / ``at_50``: the distance from none where success first falls to 90 % / 50 % (−inf:
    already at the first level, inf: never within the ladder). Only the models that ran every
    level of the ladder (areas over different spans would not compare); ``complete=False``
    keeps the others, over their own levels."""
    t = success_by_level(df, knob, among)
    n_levels = t["level"].nunique()
    out = []
    for label, g in t.groupby(LABEL, sort=True):
        if complete and len(g) < n_levels:
            continue
        x, y = g["distance"].to_numpy(float), g["rate"].to_numpy(float)
        span = x[-1] - x[0]
        if len(x) > 1 and span > 0:
            auc = float(np.sum((y[1:] + y[:-1]) / 2 * np.diff(x)) / span)
        else:
            auc = float(y.mean())
        out.append({"model": label, "levels": len(x), "baseline": float(y[0]), "auc": auc,
                    "relative_auc": auc / y[0] if y[0] > 0 else math.nan,
                    "at_90": crossing(x, y, 0.9), "at_50": crossing(x, y, 0.5)})
    return pd.DataFrame(out, columns=["model", "levels", "baseline", "auc", "relative_auc",
                                      "at_90", "at_50"])


def degradation_table(df: pd.DataFrame, knob: str, among: list[str] | None = None) -> pd.DataFrame:
    """:func:`degradation` for a results page, best area first."""
    d = degradation(df, knob, among).sort_values(["auc", "model"], ascending=[False, True])
    lv = ladder_rows(df, knob, among)
    sign = -1.0 if (lv["level"] < none_value(df[knob])).any() else 1.0   # a ladder below none
    first, last = lv.loc[lv["distance"].idxmin(), "level"], lv.loc[lv["distance"].idxmax(), "level"]
    return pd.DataFrame({
        "model": d["model"], "success at none": [f"{v:.0%}" for v in d["baseline"]],
        "area (0–1)": [f"{v:.2f}" for v in d["auc"]],
        "area / success at none": ["—" if pd.isna(v) else f"{v:.2f}" for v in d["relative_auc"]],
        f"{knob} at 90%": [_crossing_text(v, first, last, sign) for v in d["at_90"]],
        f"{knob} at 50%": [_crossing_text(v, first, last, sign) for v in d["at_50"]],
    })


def plot_noise_ladder(df: pd.DataFrame, knob_list: list[str] | None = None,
                      title: str | None = None) -> Figure:
    """One panel per knob: success (95 % Wilson band) against the knob's level, one line per
    model label, the same colour for a model in every panel."""
    knob_list = knobs(df) if knob_list is None else knob_list
    if not knob_list:
        raise fail("knob_list", knob_list, f"one or more noise knobs of the results "
                   f"({[c for c in df.columns if c.startswith('noise.')]})", as_typed=True)
    among = knobs(df)
    labels = sorted(set(with_label(df)[LABEL]))
    colour = {lab: f"C{i % 10}" for i, lab in enumerate(labels)}
    fig = Figure(figsize=(3.3 * len(knob_list) + 2.6, 3.4), layout="constrained")
    axes = fig.subplots(1, len(knob_list), sharey=True, squeeze=False)[0]
    for ax, knob in zip(axes, knob_list, strict=True):
        t = success_by_level(df, knob, among)
        for label, g in t.groupby(LABEL, sort=True):
            x = g["level"].to_numpy(float)
            ax.plot(x, g["rate"], marker="o", ms=3.5, color=colour[label], label=label, gid=label)
            ax.fill_between(x, g["low"], g["high"], color=colour[label], alpha=0.12, lw=0)
        unit = KNOBS.get(knob, ("", "", ""))[1]
        ax.set_xlabel(f"{knob} ({unit})" if unit else knob, fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[0].set_ylabel("success rate (95% Wilson band)", fontsize=8)
    seen = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    fig.legend(list(seen.values()), list(seen), loc="outside right upper", fontsize=7,
               frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def family_of(knob: str) -> str:
    """The family (physical, visual, neural) of a knob; "other" for one not in :data:`KNOBS`."""
    return KNOBS.get(knob, ("other",))[0]


def start_poses(run_dirs, trials=None) -> pd.DataFrame:
    """Each run folder's first pose (x, y, theta at t = 0) per trial, from its trial arrays:
    one row per run folder and trial. Trial i of every cell should start from the same pose."""
    from .load import trial_arrays

    rows = []
    for run in run_dirs:
        run_trials = trials
        if run_trials is None:
            from pathlib import Path
            run_trials = sorted(int(p.stem) for p in (Path(run) / "trials").glob("*.npz"))
        for i in run_trials:
            a = trial_arrays(run, int(i))
            rows.append({"run_dir": str(run), "trial": int(i), "x0": float(a["x"][0]),
                         "y0": float(a["y"][0]), "theta0": float(a["theta"][0])})
    return pd.DataFrame(rows)


def start_pose_spread(poses: pd.DataFrame) -> float:
    """The largest difference (m or rad) between run folders' start poses of the same trial
    (0: every cell starts trial i from the same pose)."""
    _need(poses, "trial", "x0", "y0", "theta0")
    spread = poses.groupby("trial")[["x0", "y0", "theta0"]].agg(lambda v: v.max() - v.min())
    return float(spread.to_numpy().max()) if len(spread) else 0.0


def noise_section(df: pd.DataFrame, reference: str = REFERENCE) -> tuple[dict[str, tuple],
                                                                         list[str]]:
    """Per family of knobs that ``df`` varies: a figure (``noise_<family>.png``) and, per knob,
    the success table, the degradation summary and the paired comparison with ``reference``,
    as markdown lines. ({}, []) if ``df`` varies no knob other than ``noise.image`` (the image
    ladder has its own section)."""
    if "model" not in df.columns or "success" not in df.columns:
        return {}, []
    found = [k for k in knobs(df) if k != "noise.image"]
    if not found:
        return {}, []
    figs, lines = {}, ["## Noise ladders", "",
                       "Each knob from none upwards with the other knobs at none; the baseline "
                       "cell (every knob at none) is each ladder's first level "
                       "(mbnav.analysis.noise).", ""]
    for family in [*FAMILIES, "other"]:
        mine = [k for k in found if family_of(k) == family]
        if not mine:
            continue
        name = f"noise_{family}.png"
        figs[name] = (plot_noise_ladder(df, mine, f"{family} noise"),
                      f"success against the level of each {family} noise knob "
                      f"({', '.join(mine)})")
        for knob in mine:
            what = KNOBS.get(knob, ("", "", ""))
            lines += [f"### {knob}" + (f" ({what[1]}): {what[2]}" if what[2] else ""), "",
                      "Successes / trials (95% Wilson interval):", "",
                      to_markdown(level_table(df, knob)), ""]
            grace = degradation_table(df, knob)
            if len(grace):
                lines += ["Graceful degradation (area under success against level, levels "
                          "scaled to [0, 1]; the level where success first falls to 90% and "
                          "50%), for the models that ran every level:", "",
                          to_markdown(grace), ""]
            paired = paired_by_start(df, knob, reference)
            if paired is not None:
                lines += [f"Each model against {reference} by start pose (trial index), "
                          "McNemar's exact p; 'all': the pairs of every level together:", "",
                          to_markdown(paired), ""]
    return figs, lines
