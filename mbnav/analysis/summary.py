"""Per-configuration summaries of a results table, and markdown rendering (no extra deps)."""

from __future__ import annotations

import pandas as pd

from .load import RUN_COLUMN, TRIAL_COLUMN
from .stats import paired_success, success_table

# Per-trial columns: they vary between trials of one configuration, so never define one.
TRIAL_VARYING = {TRIAL_COLUMN, "seed", "trial_seed", "world.seed", "noise.seed", "rng_seed"}
SCALARS = {"final_distance", "success", "mean_deviation", "max_deviation", "coverage",
           "n_collisions", "steps", "time_per_step_s", "final_x", "final_y", "model",
           "encoder", "readout"}


def config_columns(df: pd.DataFrame) -> list[str]:
    """Parameter columns that differ between run folders but not within one (the grid axes)."""
    cols = []
    for c in df.columns:
        if (c in TRIAL_VARYING or c in SCALARS or c == RUN_COLUMN or c.startswith("hydra")
                or c.endswith("_bits")):
            continue
        if df[c].astype(str).nunique(dropna=False) < 2:
            continue
        per_run = df.groupby(RUN_COLUMN)[c].agg(lambda s: s.astype(str).nunique(dropna=False))
        if (per_run <= 1).all():
            cols.append(c)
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


def _fmt(v: object) -> str:
    if v is None or (not isinstance(v, str) and pd.isna(v)):
        return "–"
    if isinstance(v, float):
        if v.is_integer() and abs(v) >= 1:
            return f"{int(v):,}" if abs(v) >= 1e4 else f"{int(v)}"
        return f"{v:,.0f}" if abs(v) >= 100 else f"{v:.3g}"
    if isinstance(v, int) and not isinstance(v, bool):
        return f"{v:,}" if abs(v) >= 1e4 else str(v)
    return str(v).replace("|", "\\|")


def to_markdown(table: pd.DataFrame) -> str:
    """A GitHub-markdown table of ``table`` (floats to 3 significant digits, NaN as –)."""
    head = "| " + " | ".join(map(str, table.columns)) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join([head, rule, *body])
