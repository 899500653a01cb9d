"""A suite of instances: success pooled over routes and world instances, with intervals that
treat instances as clusters.

An *instance* is (world, ``world.seed``, route): a named route (``route.name``) or a random one
(``route.name=random`` with ``route.seed``). A *cell* is a model configuration (by default the
``model``, ``readout`` and ``encoder.n_kc`` columns of :func:`mbnav.analysis.load_results`).
Trial i of every cell on an instance starts from the same pose with the same noise, so cells
are paired within an instance.

- :func:`validity`: an instance is valid when the reference model (perfect memory, Euclidean)
  succeeds in at least ``threshold`` of its trials (default 9 of 10);
- :func:`pooled`: per cell, the pooled success rate Σ successes / Σ trials over instances, a
  95 % interval from a bootstrap over instances (instances drawn with replacement, each with all
  its trials: the trials of one instance are not independent of each other), and the quartiles
  of the per-instance rates (the spread across instances);
- :func:`paired`: two cells compared instance by instance (mean difference of the rates, its
  bootstrap interval, and on how many instances each is ahead);
- :func:`nkc_reaching`: the smallest N_KC at which a model's pooled rate reaches a target (or
  comes within ``points`` of the reference's), with a bootstrap interval;
- :func:`difficulty`: per instance, the reference's rate and the smallest N_KC at which each
  hash model reaches the target there.

>>> import pandas as pd
>>> df = pd.DataFrame({"model": ["A"] * 4, "world.name": "w", "world.seed": [0, 0, 1, 1],
...                    "route.name": "random", "route.seed": [0, 0, 1, 1],
...                    "success": [True, False, True, True]})
>>> pooled(df, cell=("model",), n_boot=200)[
...     ["model", "instances", "trials", "rate", "median"]]
  model  instances  trials  rate  median
0     A          2       4  0.75    0.75
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mbnav.config import fail

#: Columns that name an instance (those present are used).
INSTANCE_KEYS = ("world.name", "world.seed", "route.name", "route.seed")
#: Columns that name a cell (those present are used).
CELL_KEYS = ("model", "readout", "encoder.n_kc")
#: The model that decides validity: perfect memory (raw pixels, Euclidean distance).
REFERENCE = "PerfectMemory"


def _present(df: pd.DataFrame, keys) -> list[str]:
    return [k for k in keys if k in df.columns]


def with_instance(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with an ``instance`` column: ``<world>/<world seed>/<route>[:<route seed>]``."""
    if "success" not in df.columns:
        raise fail("df", f"columns {list(df.columns)[:6]}...", "a results table with a "
                   "success column (mbnav.analysis.load_results)", as_typed=True)
    out = df.copy()
    name = pd.Series("", index=out.index, dtype=object)
    for key in ("world.name", "world.seed", "route.name"):
        if key in out.columns:
            name = name + ("/" if key != "world.name" else "") + out[key].astype(str)
    if "route.seed" in out.columns:
        name = name + out["route.seed"].map(lambda v: "" if pd.isna(v) else f":{int(v)}")
    out["instance"] = name
    return out


def per_instance(df: pd.DataFrame, cell=CELL_KEYS) -> pd.DataFrame:
    """One row per cell × instance: ``n`` trials, ``successes``, ``rate``."""
    d = df if "instance" in df.columns else with_instance(df)
    by = [*_present(d, cell), "instance"]
    g = d.groupby(by, dropna=False, sort=True)["success"]
    out = g.agg(n="size", successes="sum").reset_index()
    out["successes"] = out["successes"].astype(int)
    out["rate"] = out["successes"] / out["n"]
    return out


def validity(df: pd.DataFrame, reference: str = REFERENCE, threshold: float = 0.9,
             min_trials: int = 10) -> pd.DataFrame:
    """Per instance: the reference model's trials, successes, rate and ``valid`` (rate ≥
    ``threshold`` over at least ``min_trials`` trials)."""
    if not 0.0 < threshold <= 1.0:
        raise fail("threshold", threshold, "in (0, 1]")
    d = with_instance(df)
    ref = d[d["model"] == reference] if "model" in d.columns else d.iloc[:0]
    if ref.empty:
        raise fail("reference", reference, f"a model of the results "
                   f"({', '.join(map(str, d.get('model', pd.Series()).unique()))})")
    world = ref.groupby("instance")["world.name"].first() if "world.name" in ref else None
    out = per_instance(ref, cell=()).set_index("instance")
    out["valid"] = (out["n"] >= min_trials) & (out["rate"] >= threshold - 1e-12)
    if world is not None:
        out.insert(0, "world", world)
    return out.reset_index()


def valid_fraction(valid: pd.DataFrame) -> pd.DataFrame:
    """Per world: instances, valid instances and their fraction (from :func:`validity`)."""
    by = "world" if "world" in valid.columns else None
    g = valid.groupby(by) if by else valid.groupby(lambda _: "all")
    out = g["valid"].agg(instances="size", valid="sum").reset_index()
    out["fraction"] = out["valid"] / out["instances"]
    return out


def _matrices(df: pd.DataFrame, cell) -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """(cells, successes (C, I), trials (C, I)) over the instances of ``df``."""
    pi = per_instance(df, cell)
    keys = _present(pi, cell)
    idx = keys if keys else None
    s = pi.pivot_table(index=idx, columns="instance", values="successes", aggfunc="sum",
                       fill_value=0, dropna=False) if idx else \
        pi.pivot_table(columns="instance", values="successes", aggfunc="sum", fill_value=0)
    n = pi.pivot_table(index=idx, columns="instance", values="n", aggfunc="sum", fill_value=0,
                       dropna=False) if idx else \
        pi.pivot_table(columns="instance", values="n", aggfunc="sum", fill_value=0)
    cells = s.index.to_frame(index=False) if idx else pd.DataFrame(index=[0])
    s, n = s.to_numpy(float), n.to_numpy(float)
    ran = n.sum(axis=1) > 0                 # dropna=False crosses the keys: drop empty cells
    return cells[ran].reset_index(drop=True), s[ran], n[ran]


def _draws(n_instances: int, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot, I) how often each instance is drawn in each bootstrap resample."""
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, n_instances, size=(n_boot, n_instances))
    return np.stack([np.bincount(p, minlength=n_instances) for p in picks]).astype(float)


def pooled(df: pd.DataFrame, cell=CELL_KEYS, n_boot: int = 2000, seed: int = 0,
           confidence: float = 0.95) -> pd.DataFrame:
    """Per cell: instances, trials, pooled ``rate``, bootstrap ``low``/``high`` over instances,
    and the quartiles ``q1``/``median``/``q3`` of the per-instance rates."""
    if not 0.0 < confidence < 1.0:
        raise fail("confidence", confidence, "in (0, 1)")
    cells, s, n = _matrices(df, cell)
    w = _draws(s.shape[1], n_boot, seed)                      # (B, I)
    with np.errstate(invalid="ignore", divide="ignore"):
        boot = (w @ s.T) / (w @ n.T)                          # (B, C)
        rates = np.where(n > 0, s / np.where(n > 0, n, 1), np.nan)
    a = (1.0 - confidence) / 2
    out = cells.copy()
    out["instances"] = (n > 0).sum(axis=1)
    out["trials"] = n.sum(axis=1).astype(int)
    out["rate"] = s.sum(axis=1) / n.sum(axis=1)
    out["low"] = np.nanquantile(boot, a, axis=0)
    out["high"] = np.nanquantile(boot, 1 - a, axis=0)
    for name, q in (("q1", 0.25), ("median", 0.5), ("q3", 0.75)):
        out[name] = np.nanquantile(rates, q, axis=1)
    return out


def paired(df: pd.DataFrame, a: dict, b: dict, n_boot: int = 2000, seed: int = 0,
           confidence: float = 0.95) -> dict:
    """Cell ``a`` against cell ``b`` (each ``{column: value}``) on the instances both ran:
    mean of (rate_a − rate_b) over instances, its bootstrap interval, and the instances where
    a is ahead, behind or level."""
    pi = per_instance(df, tuple({*a, *b}))
    rates = []
    for sel in (a, b):
        m = np.logical_and.reduce([pi[k] == v for k, v in sel.items()])
        rates.append(pi[m].set_index("instance")["rate"])
    ra, rb = rates[0].align(rates[1], join="inner")
    if ra.empty:
        raise fail("a", a, f"a cell that shares instances with b={b}", as_typed=True)
    diff = (ra - rb).to_numpy()
    w = _draws(len(diff), n_boot, seed)
    boot = (w @ diff) / w.sum(axis=1)
    q = (1.0 - confidence) / 2
    return {"instances": len(diff), "mean_difference": float(diff.mean()),
            "low": float(np.quantile(boot, q)), "high": float(np.quantile(boot, 1 - q)),
            "ahead": int((diff > 0).sum()), "behind": int((diff < 0).sum()),
            "level": int((diff == 0).sum())}


def _smallest(nkc: np.ndarray, rates: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Per row of ``rates`` (…, K) over increasing ``nkc`` (K,): the smallest N_KC whose rate
    reaches ``goal`` (…,), inf where none does."""
    hit = rates >= goal[..., None] - 1e-12
    first = np.where(hit.any(axis=-1), hit.argmax(axis=-1), -1)
    return np.where(first >= 0, nkc[np.maximum(first, 0)], np.inf)


def nkc_reaching(df: pd.DataFrame, model: str, target: float = 0.9, *,
                 within: float | None = None, reference: str = REFERENCE, n_boot: int = 2000,
                 seed: int = 0, confidence: float = 0.95) -> dict:
    """The smallest N_KC at which ``model``'s pooled rate reaches ``target`` — or, with
    ``within`` (e.g. 0.02), comes within that of ``reference``'s pooled rate — and its bootstrap
    interval over instances (inf: not reached within the grid)."""
    d = with_instance(df)
    m = d[d["model"] == model]
    if m.empty:
        raise fail("model", model, f"a model of the results ({', '.join(d['model'].unique())})",
                   as_typed=True)
    cells, s, n = _matrices(m, ("encoder.n_kc",))
    order = np.argsort(cells["encoder.n_kc"].to_numpy(float))
    nkc, s, n = cells["encoder.n_kc"].to_numpy(float)[order], s[order], n[order]
    w = _draws(s.shape[1], n_boot, seed)
    full = np.ones((1, s.shape[1]))
    if within is not None:
        _, rs, rn = _matrices(d[d["model"] == reference], ())
        rs, rn = rs.reshape(1, -1), rn.reshape(1, -1)
        inst = sorted(d.loc[d["model"] == model, "instance"].unique())
        ref_inst = sorted(d.loc[d["model"] == reference, "instance"].unique())
        if inst != ref_inst:
            raise fail("within", within, "used where the model and the reference ran the same "
                       "instances", as_typed=True)
        goal = lambda ww: ((ww @ rs.T) / (ww @ rn.T))[:, 0] - within  # noqa: E731
    else:
        goal = lambda ww: np.full(len(ww), float(target))  # noqa: E731
    point = _smallest(nkc, ((full @ s.T) / (full @ n.T)), goal(full))[0]
    boot = _smallest(nkc, (w @ s.T) / (w @ n.T), goal(w))
    q = (1.0 - confidence) / 2
    low, high = np.quantile(boot, [q, 1 - q], method="inverted_cdf")   # inf stays inf
    return {"model": model, "n_kc": float(point), "low": float(low), "high": float(high),
            "goal": f"within {within:g} of {reference}" if within is not None
            else f"rate >= {target:g}"}


def difficulty(df: pd.DataFrame, reference: str = REFERENCE, target: float = 0.9) -> pd.DataFrame:
    """Per instance: the reference's rate, and per hash model the smallest N_KC at which it
    reaches ``target`` there (inf: not within the grid)."""
    pi = per_instance(with_instance(df), ("model", "encoder.n_kc"))
    out = pi[pi["model"] == reference].set_index("instance")[["rate"]]
    out = out.rename(columns={"rate": f"{reference} rate"})
    for model, g in pi[pi["model"] != reference].groupby("model"):
        g = g.dropna(subset=["encoder.n_kc"]).sort_values("encoder.n_kc")
        reach = g[g["rate"] >= target - 1e-12].groupby("instance")["encoder.n_kc"].min()
        out[f"{model} N_KC at {target:.0%}"] = reach.reindex(out.index).fillna(np.inf)
    return out.reset_index()


def is_suite(df: pd.DataFrame) -> bool:
    """True when ``df`` spans two or more instances (world seeds or routes)."""
    return "success" in df.columns and with_instance(df)["instance"].nunique() >= 2


def restrict_to_valid(df: pd.DataFrame, valid: pd.DataFrame) -> pd.DataFrame:
    """The rows of ``df`` on the instances :func:`validity` marks valid."""
    d = with_instance(df)
    keep = set(valid.loc[valid["valid"], "instance"])
    return d[d["instance"].isin(keep)]


def paired_with_reference(df: pd.DataFrame, reference: str = REFERENCE, n_boot: int = 2000,
                          seed: int = 0) -> pd.DataFrame:
    """Every other cell against ``reference`` on the instances both ran (:func:`paired`)."""
    d = with_instance(df)
    keys = _present(d, CELL_KEYS)
    rows = []
    cells = d[d["model"] != reference][keys].drop_duplicates()
    for _, cell in cells.iterrows():
        sel = {k: cell[k] for k in keys if not pd.isna(cell[k])}
        out = paired(d, sel, {"model": reference}, n_boot=n_boot, seed=seed)
        rows.append({**{k: cell[k] for k in keys}, **out})
    return pd.DataFrame(rows)


def plot_pooled(df: pd.DataFrame, n_boot: int = 2000, seed: int = 0):
    """Fig. 4A over a suite: pooled success against N_KC with its bootstrap interval, one panel
    per world, one line per model (and readout); perfect memory as a band."""
    from matplotlib.figure import Figure

    d = with_instance(df)
    worlds = sorted(d["world.name"].unique()) if "world.name" in d else ["all"]
    fig = Figure(figsize=(5.2 * len(worlds), 4.2), layout="constrained")
    axes = fig.subplots(1, len(worlds), squeeze=False)[0]
    for ax, world in zip(axes, worlds, strict=True):
        w = d[d["world.name"] == world] if "world.name" in d else d
        table = pooled(w, n_boot=n_boot, seed=seed)
        n_inst = w["instance"].nunique()
        hashed = table.dropna(subset=["encoder.n_kc"]) if "encoder.n_kc" in table else table[:0]
        group = [k for k in ("model", "readout") if k in hashed.columns]
        for name, g in hashed.groupby(group, dropna=False):
            g = g.sort_values("encoder.n_kc")
            label = " + ".join(str(v) for v in (name if isinstance(name, tuple) else (name,))
                               if not pd.isna(v) and v != "StoredMemory")
            line, = ax.plot(g["encoder.n_kc"], 100 * g["rate"], marker="o", label=label)
            ax.fill_between(g["encoder.n_kc"], 100 * g["low"], 100 * g["high"], alpha=0.15,
                            color=line.get_color())
        ref = table[table["model"] == REFERENCE] if "model" in table else table[:0]
        if len(ref):
            r = ref.iloc[0]
            ax.axhspan(100 * r["low"], 100 * r["high"], color="grey", alpha=0.2)
            ax.axhline(100 * r["rate"], color="grey", ls="--", label="perfect memory")
        ax.set_xscale("log")
        ax.set_ylim(0, 102)
        ax.set_xlabel("N_KC (hash length)")
        ax.set_ylabel("success, pooled over instances (%)")
        ax.set_title(f"{world}: {n_inst} instance(s)")
        ax.legend(fontsize=7, loc="lower right")
    return fig
