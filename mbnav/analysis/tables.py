"""Tables of result files: per-step times recorded by runs, and Table 2 beside measured times.

Tables 1 and 2 themselves and the measured encode/novelty times build models and codecs:
:mod:`mbnav.measure.tables` (``model_size_table``, ``operation_table``, ``timing_table``).
Nothing here imports torch.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mbnav.config import fail


def step_time_table(df: pd.DataFrame) -> pd.DataFrame:
    """Median and 90th-percentile closed-loop time per control step, per model and N_KC."""
    if "time_per_step_s" not in df.columns:
        raise fail("df", "a table without time_per_step_s", "a table with a time_per_step_s "
                   "column (from mbnav.run)", as_typed=True)
    by = ["model", "encoder.n_kc"] if "encoder.n_kc" in df.columns else ["model"]
    g = df.groupby(by, dropna=False)["time_per_step_s"]
    out = pd.DataFrame({"trials": g.size(), "median step (ms)": 1e3 * g.median(),
                        "p90 step (ms)": 1e3 * g.quantile(0.9)})
    return out.reset_index()


def operations_with_times(ops: pd.DataFrame, times: pd.DataFrame) -> pd.DataFrame:
    """Table 2 (``operation_table``) with the measured times (``timing_table``) beside it.

    Rows are matched on model and N_KC (perfect memory on model alone). An MBON row keeps its
    encoder's encoding counts; its evaluating counts are left empty (Table 2 counts distances to
    stored items, not the MBON's Σ w·y).
    """
    times = times.copy()
    key = times["model"].str.replace(" + MBON", "", regex=False)
    perfect = key == "PerfectMemory"
    ops = ops.copy()
    ops_perfect = ops["model"] == "PerfectMemory"
    ops["_key"] = ops["model"] + ":" + ops["N_KC"].astype(str).where(~ops_perfect, "")
    times["_key"] = key + ":" + times["N_KC"].astype(str).where(~perfect, "")
    out = times.merge(ops.drop(columns=["model", "N_KC"]), on="_key", how="outer")
    mbon = out["model"].str.endswith("+ MBON").fillna(False)
    out.loc[mbon, [c for c in out.columns if c.startswith("evaluating:")]] = np.nan
    return out.drop(columns="_key")
