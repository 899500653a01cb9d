"""MBON capacity: the formula's false-familiar rate against rates measured on real views.

Measuring a false-familiar rate needs the encoder and the MBON themselves: the functions below
build FlyHash encoders and MBONs (``mbnav.models``, torch, imported inside them, so importing
this module stays light). The route views they hash are the stored training views of a run
(``mbnav.analysis.route_views``); the table they return is plotted by
:func:`mbnav.analysis.capacity.plot_false_familiar`.

Theory. An MBON starts with all KC→MBON weights at 1; learning a view depresses (to 0, at
learning rate 1) the weight of every KC active in its hash. A query is *false familiar* when its
novelty Σ w·y is 0, i.e. every KC it activates was depressed. If each KC is active with
probability κ, independently across KCs and across the m learned views and the query,

    p_err(m) = (1 − κ (1 − κ)^m)^{N_KC}                                           (1)

(``mbnav.theory.p_err``; ``theory.p_err_fixed_k`` is its exact form for codes with exactly
k = round(κ·N_KC) ones, as k-WTA makes them). Four measured rates test the independence:

* ``control`` — uniformly random k-subsets stored and queried: independence holds by
  construction, so this matches ``predicted_fixed_k`` (checks the formula and the MBON).
* ``random_views`` — uniform random *images* stored and queried through FlyHash. Their pixels are
  independent but their hashes are not: pixels are non-negative, so a KC's drive grows with its
  fan-in (Binomial(N_PN, θ) PNs), and the same high-fan-in KCs win the k-WTA for every image.
  Stored hashes overlap, depress fewer distinct KCs than 1 − (1 − κ)^m, yet a query activates
  exactly those KCs: false familiarity far ABOVE (1).
* ``route`` — even-indexed route views stored, the odd-indexed (held-out, between two stored
  ones) queried. Consecutive views along a route are alike, so the query shares most active KCs
  with its stored neighbours: the highest rate, far above (1). For route following this
  "false" familiarity is the wanted generalisation along the route.
* ``random`` — route views stored, random images queried. Two effects pull against each other:
  the alike route views depress few distinct KCs (D well below 1 − (1 − κ)^m), which lowers the
  rate below (1); the high-fan-in KCs that every hash shares raise it. Which wins depends on
  the world's views; ``predicted_measured_D`` isolates the first effect.

``predicted_measured_D`` puts the measured depressed fraction D of the stored route views into
the formula, p = (1 − κ (1 − D))^{N_KC}: it still assumes the query independent of the memory,
which is why it does not recover the route-view rate.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mbnav import theory
from mbnav.config import fail


def _false_familiar(stored, queries: dict, n_kc: int) -> dict[str, float]:
    """Learn ``stored`` codes (B, N_KC) bool in a fresh MBON; fraction of each query set at 0."""
    from mbnav.models import MBON

    mbon = MBON(n_kc=n_kc, learning_rate=1.0)
    mbon.learn(stored)
    out = {"D": float(np.asarray(stored).any(axis=0).mean())}
    for name, q in queries.items():
        out[name] = float((mbon.novelty(q).numpy() <= 0).mean())
    return out


def _random_codes(rng: np.random.Generator, n: int, n_kc: int, k: int) -> np.ndarray:
    codes = np.zeros((n, n_kc), dtype=bool)
    for row in codes:
        row[rng.choice(n_kc, size=k, replace=False)] = True
    return codes


def _one_seed(views, n_kc, kappa, seed, n_random, rng) -> dict[str, float]:
    from mbnav.models import FlyHash

    enc = FlyHash(n_pn=views.shape[1], n_kc=int(n_kc), kappa=kappa, seed=seed)
    code = lambda x: enc(x).numpy().astype(bool)  # noqa: E731   (B, N_KC) bool
    stored, held_out = code(views[0::2]), code(views[1::2])
    m = len(stored)
    rand_q = code(rng.integers(0, 256, (n_random, views.shape[1]), dtype=np.uint8))
    rand_s = code(rng.integers(0, 256, (m, views.shape[1]), dtype=np.uint8))
    r = _false_familiar(stored, {"route": held_out, "random": rand_q}, n_kc)
    rv = _false_familiar(rand_s, {"random_views": rand_q}, n_kc)
    c = _false_familiar(_random_codes(rng, m, n_kc, enc.k),
                        {"control": _random_codes(rng, n_random, n_kc, enc.k)}, n_kc)
    return {"k": enc.k, "m": m, "route": r["route"], "random": r["random"],
            "random_views": rv["random_views"], "control": c["control"],
            "depressed_fraction": r["D"], "random_views_depressed_fraction": rv["D"],
            "control_depressed_fraction": c["D"]}


def false_familiar_rates(views: np.ndarray, n_kcs: list[int], kappa: float = 0.05,
                         n_seeds: int = 10, n_random: int = 200, seed: int = 0) -> pd.DataFrame:
    """Predicted and measured false-familiar rates for FlyHash + MBON, one row per N_KC.

    ``views`` (N, n_pn) uint8 route views in route order; m = ⌈N/2⌉ are stored. Measured
    columns (``route``, ``random``, ``random_views``, ``control``, see the module docstring) and
    depressed fractions are means over ``n_seeds`` encoder seeds. ``predicted`` is formula (1),
    ``predicted_fixed_k`` its exact fixed-k form, ``independent_depressed_fraction`` is
    1 − (1 − κ)^m, ``predicted_measured_D`` is (1) with the measured depressed fraction.
    """
    views = np.asarray(views)
    if views.ndim != 2 or len(views) < 2:
        raise fail("views.shape", views.shape, "(N >= 2, n_pn)")
    if n_seeds < 1:
        raise fail("n_seeds", n_seeds, ">= 1")
    if n_random < 1:
        raise fail("n_random", n_random, ">= 1")
    rng = np.random.default_rng(seed)
    rows = []
    for n_kc in n_kcs:
        runs = pd.DataFrame([_one_seed(views, int(n_kc), kappa, seed + s, n_random, rng)
                             for s in range(n_seeds)])
        k, m = int(runs["k"].iloc[0]), int(runs["m"].iloc[0])
        row = {"n_kc": int(n_kc), "kappa": kappa, "k": k, "m": m, "n_seeds": n_seeds,
               "predicted": theory.p_err(m, int(n_kc), kappa),
               "predicted_fixed_k": theory.p_err_fixed_k(m, int(n_kc), k),
               "independent_depressed_fraction": 1.0 - (1.0 - kappa) ** m}
        row.update(runs.drop(columns=["k", "m"]).mean().to_dict())
        row["predicted_measured_D"] = float(
            (1.0 - kappa * (1.0 - row["depressed_fraction"])) ** int(n_kc))
        rows.append(row)
    return pd.DataFrame(rows)


def capacity_table(views: np.ndarray, n_kcs: list[int], kappas: list[float] = (0.05, 0.1),
                   n_seeds: int = 10, n_random: int = 200, seed: int = 0) -> pd.DataFrame:
    """:func:`false_familiar_rates` for each κ in ``kappas``, concatenated."""
    return pd.concat([false_familiar_rates(views, n_kcs, k, n_seeds, n_random, seed)
                      for k in kappas], ignore_index=True)
