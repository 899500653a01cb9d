"""Stored memory against the MBON readout variants: one table and one figure over memory bits.

Each configuration (readout variant × κ × N_KC) is one row of :func:`readout_table`:

    rate ± 95% Wilson interval, median final distance (m), memory bits (what the readout holds
    after training: stored memory n_views·N_KC, an MBON N_KC at η = 1, two MBONs 2·N_KC, 32 bits a
    weight at η < 1), views learned, and the capacity side of the MBONs (mean per trial):
    silenced fraction, measured false-familiar rate on random images and the formula's
    (1 − κ(1 − κ)^m)^N_KC (:mod:`mbnav.models.readout_capacity`), extra renders per period.

The variant label names the readout and what differs from its default: ``memory Δ=0.1 s``
(views every 0.1 s), ``MBON η=0.5 2-bit Δ=0.1 s``, ``bilateral``, ``opponent ±45°``, and the
steering when it is not the lateral law: ``scan 7×60°/5`` (an MBON with ``steering=scan``,
spelled ``readout=mbon_scan``; another readout that scans reads e.g. ``memory scan 7×60°/5``).

Tables written before steering was a config group of its own name the scanning MBON
``readout._target_=mbnav.models.ScanningMBON`` with ``readout.every``, ``readout.arc_deg``,
``readout.samples``; :func:`with_steering_columns` (applied by :func:`readout_table` and
:func:`variant_label`) reads them as today's ``readout._target_=mbnav.models.MBON`` with
``steering._target_=mbnav.nav.ScanSteering`` and ``steering.every``, ... (:data:`LEGACY_SCAN`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from mbnav.results import LEGACY_SCAN, LEGACY_SCAN_TARGET, MBON_TARGET, SCAN_TARGET

from .stats import success_table

NKC, KAPPA = "encoder.n_kc", "encoder.kappa"
_NAMES = {"StoredMemory": "memory", "MBON": "MBON", "BilateralMBON": "bilateral",
          "OpponentMBON": "opponent"}
CAPACITY = ("silenced_fraction", "false_familiar", "false_familiar_theory")


def _is_legacy_scan(frame: pd.DataFrame) -> pd.Series:
    target = frame.get("readout._target_", pd.Series(None, index=frame.index)).astype(object)
    short = frame.get("readout", pd.Series(None, index=frame.index)).astype(object)
    return (target == LEGACY_SCAN_TARGET) | (short == "ScanningMBON")


def with_steering_columns(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the rows of an old scanning MBON (module docstring) in today's columns: the
    readout an MBON (``readout._target_``, ``readout``, the ``model`` label), the scan in
    ``steering._target_`` and ``steering.every`` / ``arc_deg`` / ``samples``, no
    ``steering.alpha`` (a scan has no gain; old tables recorded the unused one). Other rows,
    and a table without such rows, are returned unchanged (a copy)."""
    d = df.copy()
    old = _is_legacy_scan(d)
    if not old.any():
        return d
    for was, now in LEGACY_SCAN.items():
        if was in d:
            if now not in d:
                d[now] = pd.Series(np.nan, index=d.index, dtype=object)
            d[now] = d[now].astype(object)
            d.loc[old, now] = d.loc[old, was]
            d.loc[old, was] = np.nan
            if d[was].isna().all():
                d = d.drop(columns=was)
    if "steering._target_" not in d:
        d["steering._target_"] = pd.Series(np.nan, index=d.index, dtype=object)
    d.loc[old, "steering._target_"] = SCAN_TARGET
    if "steering.alpha" in d:
        d.loc[old, "steering.alpha"] = np.nan
    if "readout._target_" in d:
        d.loc[old, "readout._target_"] = MBON_TARGET
    if "readout" in d:
        d.loc[old, "readout"] = "MBON"
    if "model" in d:
        d.loc[old, "model"] = d.loc[old, "model"].astype(str).str.replace(
            "ScanningMBON", "MBON + scan", regex=False)
    return d


def _get(row: pd.Series, key: str):
    v = row.get(key)
    return None if v is None or (isinstance(v, float) and np.isnan(v)) else v


def variant_label(row: pd.Series) -> str:
    """Short name of a trial's readout variant and its steering (see the module docstring)."""
    if row.get("readout._target_") == LEGACY_SCAN_TARGET or row.get("readout") == "ScanningMBON":
        row = with_steering_columns(row.to_frame().T).iloc[0]
    ro = row.get("readout") or str(row.get("readout._target_", "")).rsplit(".", 1)[-1]
    name = _NAMES.get(ro, ro)
    lr = _get(row, "readout.learning_rate")
    if lr is not None and float(lr) != 1.0:
        name += f" η={float(lr):g}"
    if _get(row, "readout.weight_bits") is not None:
        name += f" {int(row['readout.weight_bits'])}-bit"
    if ro == "OpponentMBON" and _get(row, "readout.turn_deg") is not None:
        name += f" ±{float(row['readout.turn_deg']):g}°"
    if _get(row, "steering._target_") == SCAN_TARGET:
        scan = (f"{int(row['steering.samples'])}×{float(row['steering.arc_deg']):g}°"
                f"/{int(row['steering.every'])}")
        name = f"scan {scan}" if name == "MBON" else f"{name} scan {scan}"
    dt = _get(row, "trial.snapshot_interval")
    if dt is not None and float(dt) != 0.5:
        name += f" Δ={float(dt):g} s"
    return name


def readout_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per (variant, κ, N_KC): success, median final distance, bits, capacity."""
    d = with_steering_columns(df)
    d["variant"] = d.apply(variant_label, axis=1)
    by = ["variant", KAPPA, NKC]
    table = success_table(d, by=by)
    extra = {"memory_bits": "median"}
    extra.update({c: "mean" for c in ("n_views", *CAPACITY) if c in d})
    g = d.groupby(by, dropna=False, sort=True)
    more = g.agg(extra).reset_index()
    if "extra_renders" in d:
        more["extra_renders_per_period"] = (g["extra_renders"].sum()
                                            / g["steps"].sum()).to_numpy()
    out = table.merge(more, on=by, how="left")
    out["memory_bits"] = out["memory_bits"].astype("int64")
    return out.sort_values([KAPPA, NKC, "memory_bits", "variant"]).reset_index(drop=True)


def plot_readouts(table: pd.DataFrame) -> Figure:
    """Success rate (with Wilson bars) and median final distance against memory bits (log x);
    one colour per variant, solid κ = 0.05 / dashed κ = 0.1, points joined along N_KC."""
    fig = Figure(figsize=(13, 4.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    variants = sorted(table["variant"].unique())
    kappas = sorted(table[KAPPA].dropna().unique())
    for i, v in enumerate(variants):
        for j, k in enumerate(kappas):
            t = table[(table["variant"] == v) & (table[KAPPA] == k)].sort_values(NKC)
            if t.empty:
                continue
            kw = dict(color=f"C{i % 10}", ls="-" if j == 0 else "--", marker="o", ms=4,
                      label=f"{v}, κ={k:g}")
            err = np.vstack([t["rate"] - t["low"], t["high"] - t["rate"]])
            ax1.errorbar(t["memory_bits"], t["rate"], yerr=err, capsize=2, **kw)
            ax2.plot(t["memory_bits"], t["median_final_distance"], **kw)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel("memory (bits)")
        ax.grid(alpha=0.3)
    ax1.set(ylabel="success rate", ylim=(-0.03, 1.03), title="success vs memory")
    ax2.set(ylabel="median final distance (m)", yscale="log", title="final distance vs memory")
    ax2.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
               frameon=False, ncol=1 if len(variants) * len(kappas) <= 14 else 2)
    return fig
