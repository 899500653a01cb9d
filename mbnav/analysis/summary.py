"""Per-configuration summaries of a results table, and markdown rendering (pandas' ``to_markdown``,
which uses tabulate)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from mbnav.results import NEUTRAL_KEYS

from .load import RUN_COLUMN, TRIAL_COLUMN
from .stats import paired_success, success_table

# Per-trial columns: they vary between trials of one configuration, so never define one.
TRIAL_VARYING = {TRIAL_COLUMN, "seed", "trial_seed", "world.seed", "noise.seed", "rng_seed"}
SCALARS = {"final_distance", "success", "mean_deviation", "max_deviation", "coverage",
           "n_collisions", "steps", "time_per_step_s", "final_x", "final_y", "model",
           "encoder", "readout", "extra_renders", "n_views", "silenced_fraction",
           "false_familiar", "false_familiar_theory", "route_length"}


def config_columns(df: pd.DataFrame) -> list[str]:
    """Parameter columns that differ between run folders but not within one (the grid axes).

    Left out: the keys that do not change a trial (``cache_dir``, ``figures``, ...:
    :data:`mbnav.results.NEUTRAL_KEYS`), and a key recorded by some runs only (one value beside
    missing ones, as when a sweep resumed by newer code adds cells) that splits no configuration
    the other columns do not already split."""
    cols = []
    for c in df.columns:
        if (c in TRIAL_VARYING or c in SCALARS or c == RUN_COLUMN or c.startswith("hydra")
                or c.endswith("_bits") or c in NEUTRAL_KEYS):
            continue
        if df[c].astype(str).nunique(dropna=False) < 2:
            continue
        per_run = df.groupby(RUN_COLUMN)[c].agg(lambda s: s.astype(str).nunique(dropna=False))
        if (per_run <= 1).all():
            cols.append(c)

    def groups(keys):
        return len(df.groupby(["model", *keys], dropna=False)) if "model" in df else 0

    for c in list(cols):
        others = [k for k in cols if k != c]
        if df[c].nunique(dropna=True) <= 1 and groups(others) == groups(cols):
            cols.remove(c)
    return cols


def _axes(df: pd.DataFrame) -> list[str]:
    """The grid axes that name a configuration (the class paths repeat the model's name)."""
    return [c for c in config_columns(df) if c not in ("encoder._target_", "readout._target_")]


def config_table(df: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Success per configuration: model, the varying grid axes, n, rate and Wilson interval."""
    by = ["model", *_axes(df)]
    table = success_table(df, by, confidence)
    if "time_per_step_s" in df.columns:
        med = df.groupby(by, dropna=False)["time_per_step_s"].median().reset_index()
        table = table.merge(med.rename(columns={"time_per_step_s": "median_step_s"}), on=by,
                            how="left")
    return table


def paired_table(df: pd.DataFrame, reference: str = "PerfectMemory") -> pd.DataFrame | None:
    """Every configuration against ``reference`` trial by trial (:func:`.stats.paired_success`).

    Trial i of every cell of a sweep starts from the same pose, so a cell and the reference pair
    up by trial index. A cell is compared with the reference's cell that has its values of the
    axes along which the reference itself varies (e.g. ``noise.image`` in a ladder). Columns:
    the configuration's axes, ``pairs``, ``both``, ``only_<reference>``, ``only_model`` and
    McNemar's exact ``p``. None if ``df`` has no ``reference`` rows or no trial index."""
    if reference not in set(df["model"]) or TRIAL_COLUMN not in df.columns:
        return None
    axes = _axes(df)
    ref = df[df["model"] == reference]
    match = [c for c in axes if ref[c].astype(str).nunique(dropna=False) > 1]
    rows = []
    for key, cell in df[df["model"] != reference].groupby(["model", *axes], dropna=False,
                                                          sort=True):
        values = dict(zip(["model", *axes], key, strict=True))
        mine = ref
        for c in match:
            mine = mine[mine[c].astype(str) == str(values[c])]
        try:
            out = paired_success(pd.concat([cell, mine]), values["model"], reference,
                                 on=TRIAL_COLUMN)
        except ValueError:   # no reference cell here, several of them, or no common trial
            continue
        rows.append({**values, "pairs": out["pairs"], "both": out["both"],
                     f"only_{reference}": out["only_b"], "only_model": out["only_a"],
                     "p": out["p"]})
    return pd.DataFrame(rows) if rows else None


def _is_number(v: object) -> bool:
    return (isinstance(v, (int, float, np.integer, np.floating))
            and not isinstance(v, (bool, np.bool_)))


def _missing(v: object) -> bool:
    return v is None or v is pd.NA or (isinstance(v, (float, np.floating)) and np.isnan(v))


def column_format(values) -> str:
    """The one format spec for a column's numbers: ``,d`` if every number is a whole number;
    ``.3g`` (3 significant digits) if none reaches 1000; else fixed decimals with thousands
    separators, as many (0 to 3) as give its smallest value 3 significant digits (``,.0f`` when
    none is below 100), so 32,000 never turns into 3.2e+04 beside 71.6."""
    nums = [float(v) for v in values if _is_number(v) and not _missing(v)]
    finite = [abs(v) for v in nums if np.isfinite(v)]
    if all(np.isfinite(v) and v.is_integer() for v in nums):
        return ",d"
    if not finite or max(finite) < 1000:
        return ".3g"
    smallest = min((v for v in finite if v > 0), default=1.0)
    return f",.{int(np.clip(2 - np.floor(np.log10(smallest)), 0, 3))}f"


def format_column(values) -> list[str]:
    """A column's cells as text, every number in :func:`column_format`'s format, missing as –."""
    values = list(values)
    spec = column_format(values)
    out = []
    for v in values:
        if _missing(v):
            out.append("–")
        elif _is_number(v):
            out.append(format(int(v), spec) if spec == ",d" else format(float(v), spec))
        else:
            out.append(str(v).replace("|", "\\|"))
    return out


def to_markdown(table: pd.DataFrame) -> str:
    """A GitHub-markdown table of ``table`` through ``DataFrame.to_markdown``: one number format
    per column (:func:`column_format`: whole numbers with thousands separators, else 3
    significant digits or, for columns of large values, whole numbers), missing values as –,
    numeric columns right-aligned."""
    text = pd.DataFrame({i: format_column(table[c].astype(object)) for i, c in
                         enumerate(table.columns)})
    text.columns = [str(c).replace("|", "\\|") for c in table.columns]
    align = ["right" if any(_is_number(v) and not _missing(v) for v in table[c].astype(object))
             else "left" for c in table.columns]
    if table.empty:
        return text.to_markdown(index=False, disable_numparse=True)
    return text.to_markdown(index=False, disable_numparse=True, colalign=align)
