"""MBON capacity: the formula's false-familiar rate against rates measured on real views.

THE ONE ANALYSIS MODULE THAT BUILDS MODELS. Everything else in ``mbnav.analysis`` reads result
files only; measuring a false-familiar rate needs the encoder and the MBON themselves, so the
functions below import ``mbnav.models`` (torch) lazily, inside the function. The views they
hash come from a run's ``training.npz`` (key ``views``: the stored middle fields, (N, 726) uint8).

Theory. An MBON starts with all KC→MBON weights at 1; learning a view depresses (to 0, at
learning rate 1) the weight of every KC active in its hash. A query is *false familiar* when its
novelty Σ w·y is 0, i.e. every KC it activates was depressed. If each KC is active with
probability κ, independently across KCs and across the m learned views and the query,

    p_err(m) = (1 − κ (1 − κ)^m)^{N_KC}                                           (1)

(a KC spoils the false alarm iff it is active in the query, κ, and in none of the m stored
views, (1 − κ)^m). Route views break the independence: consecutive views along a route are
alike, so their hashes share KCs. Two consequences, both measured here:

* the m stored views depress fewer distinct KCs than 1 − (1 − κ)^m, so an *unrelated (random)*
  query is false familiar LESS often than (1) predicts;
* a *held-out route view* (a view between two stored ones) activates mostly the KCs its
  neighbours activated, so it is false familiar FAR MORE often than (1) predicts.

Formula (1) with the measured depressed fraction D in place of 1 − (1 − κ)^m,
p = (1 − κ (1 − D))^{N_KC}, corrects the first effect but not the second (the query is still
correlated with the memory). Random views learned and queried (the control) match (1).
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def predicted_false_familiar(n_kc: int, kappa: float, m: int) -> float:
    """Formula (1): P(novelty = 0) for an independent query after m independent stored views."""
    if n_kc < 1:
        raise ValueError(f"n_kc={n_kc} is invalid: must be >= 1")
    if not 0.0 < kappa < 1.0:
        raise ValueError(f"kappa={kappa} is invalid: must be in (0, 1)")
    if m < 0:
        raise ValueError(f"m={m} is invalid: must be >= 0")
    return float((1.0 - kappa * (1.0 - kappa) ** m) ** n_kc)


def _rates(enc, stored: np.ndarray, queries: dict[str, np.ndarray], n_kc: int) -> dict:
    import torch

    from mbnav.models import MBON

    mbon = MBON(n_kc=n_kc, learning_rate=1.0)
    codes = enc(torch.as_tensor(stored))
    mbon.learn(codes)
    out = {"depressed_fraction": float(codes.any(dim=0).float().mean())}
    for name, q in queries.items():
        nov = mbon.novelty(enc(torch.as_tensor(q)))
        out[name] = float((nov <= 0).float().mean())
    return out


def false_familiar_rates(views: np.ndarray, n_kcs: list[int], kappa: float = 0.05,
                         n_seeds: int = 10, n_random: int = 200, seed: int = 0) -> pd.DataFrame:
    """Predicted and measured false-familiar rates for FlyHash + MBON at each N_KC.

    ``views`` (N, n_pn) uint8 route views in route order. For each N_KC and each of ``n_seeds``
    encoder seeds: store the even-indexed views (m = ⌈N/2⌉) and query
      * ``route``: the odd-indexed (held-out) route views,
      * ``random``: ``n_random`` uniform random uint8 views;
    and, as the independence control, store m random views and query random views
    (``control``). Rates are means over seeds. ``predicted`` is formula (1) with that m;
    ``predicted_measured_D`` uses the measured depressed fraction D instead of 1 − (1 − κ)^m.
    """
    from mbnav.models import FlyHash

    views = np.asarray(views)
    if views.ndim != 2 or len(views) < 2:
        raise ValueError(f"views.shape={views.shape} is invalid: must be (N >= 2, n_pn)")
    if n_seeds < 1:
        raise ValueError(f"n_seeds={n_seeds} is invalid: must be >= 1")
    rng = np.random.default_rng(seed)
    stored, held_out = views[0::2], views[1::2]
    m, n_pn = len(stored), views.shape[1]
    rows = []
    for n_kc in n_kcs:
        acc: dict[str, list[float]] = {}
        for s in range(n_seeds):
            enc = FlyHash(n_pn=n_pn, n_kc=int(n_kc), kappa=kappa, seed=seed + s)
            rand_q = rng.integers(0, 256, (n_random, n_pn), dtype=np.uint8)
            rand_s = rng.integers(0, 256, (m, n_pn), dtype=np.uint8)
            r = _rates(enc, stored, {"route": held_out, "random": rand_q}, int(n_kc))
            c = _rates(enc, rand_s, {"control": rand_q}, int(n_kc))
            r["control"], r["control_depressed_fraction"] = c["control"], c["depressed_fraction"]
            for k, v in r.items():
                acc.setdefault(k, []).append(v)
        row = {"n_kc": int(n_kc), "kappa": kappa, "m": m, "n_seeds": n_seeds,
               "predicted": predicted_false_familiar(int(n_kc), kappa, m),
               "independent_depressed_fraction": 1.0 - (1.0 - kappa) ** m}
        row.update({k: float(np.mean(v)) for k, v in acc.items()})
        row["predicted_measured_D"] = float(
            (1.0 - kappa * (1.0 - row["depressed_fraction"])) ** int(n_kc))
        rows.append(row)
    return pd.DataFrame(rows)


def plot_false_familiar(table: pd.DataFrame):
    """Predicted (line) vs measured (markers) false-familiar rate against N_KC, log-log-ish.

    One line per ``kappa`` for: ``predicted``, ``route``, ``random``, ``control``; labels
    name the series and κ.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 4.2))
    ax = fig.subplots()
    styles = {"predicted": dict(ls="-", marker=None), "route": dict(ls="none", marker="o"),
              "random": dict(ls="none", marker="s"), "control": dict(ls="none", marker="x"),
              "predicted_measured_D": dict(ls=":", marker=None)}
    names = {"predicted": "formula (1)", "route": "measured, held-out route views",
             "random": "measured, random views", "control": "measured, random stored + queried",
             "predicted_measured_D": "formula with measured depressed fraction"}
    for i, (kappa, t) in enumerate(table.groupby("kappa", sort=True)):
        t = t.sort_values("n_kc")
        colour = f"C{i}"
        for col, st in styles.items():
            ax.plot(t["n_kc"], t[col], color=colour, label=f"{names[col]}, κ={kappa:g}", **st)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_ylim(-1e-4, 1.2)
    ax.set_xlabel("$N_{KC}$")
    ax.set_ylabel("false-familiar rate P(novelty = 0)")
    m = int(table["m"].iloc[0])
    ax.set_title(f"MBON false familiarity after m = {m} stored route views")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


def capacity_table(views: np.ndarray, n_kcs: list[int], kappas: list[float] = (0.05, 0.1),
                   n_seeds: int = 10, n_random: int = 200, seed: int = 0) -> pd.DataFrame:
    """:func:`false_familiar_rates` for each κ in ``kappas``, concatenated."""
    return pd.concat([false_familiar_rates(views, n_kcs, k, n_seeds, n_random, seed)
                      for k in kappas], ignore_index=True)
