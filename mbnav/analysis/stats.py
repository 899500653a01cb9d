"""Binomial confidence intervals and per-configuration success tables.

The Wilson score interval for k successes in n trials at confidence 1 − a, with
z = Φ⁻¹(1 − a/2) and p̂ = k/n:

    centre = (p̂ + z²/(2n)) / (1 + z²/n)
    half   = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/(4n²))
    (low, high) = (centre − half, centre + half)

Unlike the normal (Wald) interval it stays inside [0, 1] and is not degenerate at
p̂ = 0 or 1, which matters here: many configurations succeed in 0 % or 100 % of trials. It is
scipy's ``binomtest(k, n).proportion_ci(confidence, method="wilson")``.

>>> tuple(round(v, 4) for v in wilson_interval(8, 10))
(0.4902, 0.9433)

Two cells of one sweep are *paired*: trial i of every cell starts from the same pose with the
same noise seed (``np.random.default_rng([seed, i])``). :func:`paired_success` compares two
cells pair by pair, with McNemar's exact test on the pairs where they disagree; it can tell
apart cells whose Wilson intervals overlap. The exact McNemar test is scipy's two-sided
``binomtest`` of the discordant pairs against p = 1/2.

>>> round(mcnemar_exact(6, 28), 5)
0.0002
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from mbnav.config import fail, invalid


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval (low, high) for ``successes`` out of ``n`` Bernoulli trials."""
    if not 0.0 < confidence < 1.0:
        raise fail("confidence", confidence, "in (0, 1)", as_typed=True)
    if int(n) != n or n < 1:
        raise fail("n", n, "an integer >= 1", as_typed=True)
    if int(successes) != successes or not 0 <= successes <= n:
        raise fail("successes", successes, f"an integer in [0, n={n}]", as_typed=True)
    n, k = int(n), int(successes)
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    low = 0.0 if k == 0 else max(0.0, float(ci.low))
    high = 1.0 if k == n else min(1.0, float(ci.high))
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
        raise fail("by", missing, f"columns of the results {list(df.columns)}", as_typed=True)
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


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value for ``only_a`` and ``only_b`` discordant pairs.

    Under the null hypothesis each discordant pair goes either way with probability 1/2, so
    p = min(1, 2·P(X ≤ min(only_a, only_b))) with X ~ Binomial(only_a + only_b, 1/2)
    (scipy's two-sided ``binomtest``); p = 1 with no discordant pair."""
    for name, v in (("only_a", only_a), ("only_b", only_b)):
        if int(v) != v or v < 0:
            raise fail(name, v, "an integer >= 0", as_typed=True)
    n, k = int(only_a) + int(only_b), min(int(only_a), int(only_b))
    if n == 0:
        return 1.0
    return min(1.0, float(binomtest(k, n, p=0.5, alternative="two-sided").pvalue))


def paired_success(df: pd.DataFrame, a: str, b: str, on: str = "trial",
                   success: str = "success", model: str = "model") -> dict:
    """Compare two cells trial by trial: rows of ``df`` whose ``model`` is ``a`` and ``b`` (one
    configuration each: select the N_KC or level first), paired by ``on`` (the trial index).

    Returns ``{"pairs", "both", "only_a", "only_b", "neither", "p"}``: the counts of pairs where
    both, only one or neither succeeded, and McNemar's exact two-sided p (:func:`mcnemar_exact`).
    ValueError if a cell is missing, holds a trial twice, or the cells share no trial."""
    for c in (on, success, model):
        if c not in df.columns:
            raise fail("column", c, f"one of {list(df.columns)}")
    cells = {}
    for name in (a, b):
        rows = df[df[model] == name]
        if rows.empty:
            raise fail(model, name, f"one of {sorted(df[model].unique())}")
        dup = rows[on][rows[on].duplicated()]
        if len(dup):
            raise invalid(model, name, f"it holds {on}={dup.iloc[0]} more than once (several "
                          "configurations); select one configuration first")
        cells[name] = rows.set_index(on)[success].astype(bool)
    left, right = cells[a].align(cells[b], join="inner")
    if left.empty:
        raise fail(model, b, f"a {model} that shares a {on} with {model}={a!r} (they share "
                   "none)")
    only_a, only_b = int((left & ~right).sum()), int((~left & right).sum())
    return {"pairs": len(left), "both": int((left & right).sum()), "only_a": only_a,
            "only_b": only_b, "neither": int((~left & ~right).sum()),
            "p": mcnemar_exact(only_a, only_b)}
