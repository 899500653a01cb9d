"""Binomial confidence intervals and per-configuration success tables.

The Wilson score interval for k successes in n trials at confidence 1 − a, with
z = Φ⁻¹(1 − a/2) and p̂ = k/n:

    centre = (p̂ + z²/(2n)) / (1 + z²/n)
    half   = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/(4n²))
    (low, high) = (centre − half, centre + half)

Unlike the normal (Wald) interval it stays inside [0, 1] and is not degenerate at
p̂ = 0 or 1, which matters here: many configurations succeed in 0 % or 100 % of trials.

>>> tuple(round(v, 4) for v in wilson_interval(8, 10))
(0.4902, 0.9433)
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
import pandas as pd


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval (low, high) for ``successes`` out of ``n`` Bernoulli trials."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence={confidence} is invalid: must be in (0, 1)")
    if int(n) != n or n < 1:
        raise ValueError(f"n={n} is invalid: must be an integer >= 1")
    if int(successes) != successes or not 0 <= successes <= n:
        raise ValueError(f"successes={successes} is invalid: must be an integer in [0, n={n}]")
    n = int(n)
    p = successes / n
    z = NormalDist().inv_cdf(1.0 - (1.0 - confidence) / 2.0)
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def success_table(
    df: pd.DataFrame, by: list[str], confidence: float = 0.95, success: str = "success"
) -> pd.DataFrame:
    """One row per group of ``by``: n, successes, rate, Wilson ``low``/``high``, median distance.

    Groups whose key is missing (NaN) are kept (``dropna=False``): perfect memory has no
    ``encoder.n_kc``. Columns named in ``by`` that ``df`` lacks raise ValueError.
    """
    missing = [c for c in [*by, success] if c not in df.columns]
    if missing:
        raise ValueError(
            f"by={missing} is invalid: must be columns of the results {list(df.columns)}"
        )
    rows = []
    for key, g in df.groupby(by, dropna=False, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        ok = g[success].astype(bool)
        k, n = int(ok.sum()), len(g)
        low, high = wilson_interval(k, n, confidence)
        row = dict(zip(by, key, strict=True))
        row.update(n=n, successes=k, rate=k / n, low=low, high=high)
        if "final_distance" in g:
            row["median_final_distance"] = float(np.median(g["final_distance"]))
        rows.append(row)
    return pd.DataFrame(rows)
