"""Per-configuration summaries of a results table, and markdown rendering (no extra deps)."""

from __future__ import annotations

import pandas as pd

from .load import RUN_COLUMN, TRIAL_COLUMN
from .stats import success_table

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


def config_table(df: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Success per configuration: model, the varying grid axes, n, rate and Wilson interval."""
    by = ["model", *[c for c in config_columns(df) if c not in ("encoder._target_",
                                                               "readout._target_")]]
    table = success_table(df, by, confidence)
    if "time_per_step_s" in df.columns:
        med = df.groupby(by, dropna=False)["time_per_step_s"].median().reset_index()
        table = table.merge(med.rename(columns={"time_per_step_s": "median_step_s"}), on=by,
                            how="left")
    return table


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
