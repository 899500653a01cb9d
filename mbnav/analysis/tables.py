"""The paper's Table 1 (model sizes) and Table 2 (run-time operations), from ``mbnav.theory``,
and time tables: measured encode/novelty times and the per-step times recorded by runs.

``mbnav.theory`` is pure Python (no torch), so these tables import nothing heavy; only
:func:`timing_table` builds real models (lazily, through the models' own timing function).
"""

from __future__ import annotations

import pandas as pd

from mbnav import theory

ENCODER_NAMES = {"flyhash": "FlyHash", "lsh": "LSH", "perfect": "PerfectMemory"}


def _kappa_for(encoder: str, kappa: float) -> float | None:
    return {"flyhash": kappa, "lsh": 0.5, "perfect": None}[encoder]


def model_size_table(n_pn: int = 726, n_kcs: list[int] = (1000, 4000, 16000, 32000),
                     kappa: float = 0.05, n_items: int = 25) -> pd.DataFrame:
    """Table 1 evaluated: bits of W, of one stored item and its entropy bound, per model and N_KC.

    Columns: model, N_KC (None for perfect memory), W bits (paper), W bits as uint16 CSR,
    item bits, item entropy bound N_KC·H(κ), item as uint16 index list, memory of ``n_items``
    stored items, MBON weights (binary). Perfect memory appears once (it has no N_KC).
    """
    rows = []
    for enc in ("flyhash", "lsh", "perfect"):
        for n_kc in (n_kcs if enc != "perfect" else [n_pn]):
            k = _kappa_for(enc, kappa)
            size = theory.model_size_bits(enc, "memory", n_pn, n_kc, n_items, kappa=k)
            item = theory.item_bits(enc, n_pn, n_kc)
            rows.append({
                "model": ENCODER_NAMES[enc] + (f" κ={kappa:g}" if enc == "flyhash" else ""),
                "N_KC": None if enc == "perfect" else n_kc,
                "W bits (paper)": size["weights"],
                "W bits (CSR uint16)": size["weights_csr"],
                "item bits": item,
                "item entropy bound": (item if enc == "perfect"
                                       else theory.entropy_bound_bits(n_kc, k)),
                "item bits (index list)": (theory.csr_item_bits(n_kc, k) if enc == "flyhash"
                                           else item),
                f"memory bits ({n_items} items)": size["memory"],
                "MBON bits": None if enc == "perfect" else theory.mbon_bits(n_kc),
            })
    return pd.DataFrame(rows)


def operation_table(n_pn: int = 726, n_kcs: list[int] = (1000, 4000, 16000, 32000),
                    kappa: float = 0.05, fan_in: float = 10.0) -> pd.DataFrame:
    """Table 2 evaluated: operations to encode one view and to compare it with one stored item.

    One row per (model, N_KC); columns ``encoding: <op>`` and ``evaluating: <op>``.
    """
    rows = []
    for enc in ("flyhash", "lsh", "perfect"):
        for n_kc in (n_kcs if enc != "perfect" else [n_pn]):
            ops = theory.operation_counts(enc, n_pn, n_kc, kappa=_kappa_for(enc, kappa),
                                          fan_in=fan_in)
            row = {"model": ENCODER_NAMES[enc] + (f" κ={kappa:g}" if enc == "flyhash" else ""),
                   "N_KC": None if enc == "perfect" else n_kc}
            for phase, counts in ops.items():
                row.update({f"{phase}: {op}": v for op, v in counts.items()})
            rows.append(row)
    return pd.DataFrame(rows)


def step_time_table(df: pd.DataFrame) -> pd.DataFrame:
    """Median and 90th-percentile closed-loop time per control step, per model and N_KC."""
    if "time_per_step_s" not in df.columns:
        raise ValueError("df is invalid: must have a time_per_step_s column (from mbnav.run)")
    by = ["model", "encoder.n_kc"] if "encoder.n_kc" in df.columns else ["model"]
    g = df.groupby(by, dropna=False)["time_per_step_s"]
    out = pd.DataFrame({"trials": g.size(), "median step (ms)": 1e3 * g.median(),
                        "p90 step (ms)": 1e3 * g.quantile(0.9)})
    return out.reset_index()
