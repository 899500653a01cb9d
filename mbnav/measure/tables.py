"""The paper's Table 1 (model sizes) and Table 2 (run-time operations), and measured model times.

The counts come from ``mbnav.theory`` (pure Python); the "measured compressed" columns run a real
codec on random hashes (:mod:`mbnav.models.codecs`) and :func:`timing_table` times real models
(:mod:`mbnav.measure.timing`), both imported inside the functions that need them. The tables of
result files (per-step times of runs, Table 2 beside measured times) are
:mod:`mbnav.analysis.tables`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mbnav import theory

ENCODER_NAMES = {"flyhash": "FlyHash", "lsh": "LSH", "perfect": "PerfectMemory"}


def _kappa_for(encoder: str, kappa: float) -> float | None:
    return {"flyhash": kappa, "lsh": 0.5, "perfect": None}[encoder]


COMPRESSED = "measured compressed"


def measured_item_bits(encoder: str, n_kc: int, kappa: float, codec: str = "exact_k",
                       n_items: int = 25, seed: int = 0) -> float | None:
    """Mean bits of one stored hash as ``codec`` writes it (header and checksum included):
    ``n_items`` random hashes, FlyHash with exactly round(κ·N_KC) ones (k-WTA), LSH with
    Bernoulli(1/2) bits; None for perfect memory (pixels are not coded)."""
    if encoder == "perfect":
        return None
    from mbnav.models.codecs import make_codec

    rng = np.random.default_rng([seed, n_kc])
    if encoder == "flyhash":
        codes = rng.random((n_items, n_kc)).argsort(axis=1) < round(kappa * n_kc)
    else:
        codes = rng.random((n_items, n_kc)) < 0.5
    c = make_codec(codec, n_kc)
    return float(np.mean([c.bits(code) for code in codes]))


def model_size_table(n_pn: int = 726, n_kcs: list[int] = (1000, 4000, 16000, 32000),
                     kappa: float = 0.05, n_items: int = 25,
                     codec: str | None = "exact_k") -> pd.DataFrame:
    """Table 1 evaluated: bits of W, of one stored item and its entropy bound, per model and N_KC.

    Columns: model, N_KC (None for perfect memory), W bits (paper), W bits as uint16 CSR,
    item bits, item entropy bound N_KC·H(κ), item as uint16 index list, item as ``codec``
    measures it (:func:`measured_item_bits`), memory of ``n_items`` stored items (uncompressed
    and measured compressed), MBON weights (binary). Perfect memory appears once (it has no
    N_KC). ``codec=None`` leaves the measured columns out.
    """
    rows = []
    for enc in ("flyhash", "lsh", "perfect"):
        for n_kc in (n_kcs if enc != "perfect" else [n_pn]):
            k = _kappa_for(enc, kappa)
            size = theory.model_size_bits(enc, "memory", n_pn, n_kc, n_items, kappa=k)
            item = theory.item_bits(enc, n_pn, n_kc)
            measured = measured_item_bits(enc, n_kc, k, codec, n_items) if codec else None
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
                f"item bits ({COMPRESSED}, {codec})": measured,
                f"memory bits ({n_items} items)": size["memory"],
                f"memory bits ({n_items} items, {COMPRESSED})": (
                    size["memory"] if measured is None else n_items * measured),
                "MBON bits": None if enc == "perfect" else theory.mbon_bits(n_kc),
            })
    t = pd.DataFrame(rows)
    t["N_KC"], t["MBON bits"] = t["N_KC"].astype("Int64"), t["MBON bits"].astype("Int64")
    return t


def operation_table(n_pn: int = 726, n_kcs: list[int] = (1000, 4000, 16000, 32000),
                    kappa: float = 0.05, fan_in: float = 10.0,
                    codec: str | None = "exact_k") -> pd.DataFrame:
    """Table 2 evaluated: operations to encode one view and to compare it with one stored item.

    One row per (model, N_KC); columns ``encoding: <op>`` and ``evaluating: <op>``, and
    ``evaluating: stored bits per item (measured compressed, <codec>)``: what comparing with one
    stored item reads when the items are kept compressed (the XOR still runs on N_KC bits once
    the item is decoded). ``codec=None`` leaves it out.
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
            if codec:
                row[f"evaluating: stored bits per item ({COMPRESSED}, {codec})"] = (
                    measured_item_bits(enc, n_kc, _kappa_for(enc, kappa), codec))
            rows.append(row)
    t = pd.DataFrame(rows)
    t["N_KC"] = t["N_KC"].astype("Int64")
    return t


def _label(bench_name: str) -> str:
    """``mbnav.measure.timing`` model names → this package's ``model`` labels."""
    if bench_name.startswith("perfect"):
        return "PerfectMemory"
    if bench_name.startswith("lsh"):
        return "LSH"
    name = bench_name.replace("flyhash k=", "FlyHash κ=")
    return name


def timing_table(n_pn: int = 726, n_kcs: list[int] = (1000, 4000), kappa: float = 0.05,
                 n_stored: int = 25, batch: int = 2, repeats: int = 5,
                 number: int = 10) -> pd.DataFrame:
    """Measured µs per image to encode, to compute novelty against ``n_stored`` items, and both
    (a control step's model work), per model and N_KC, on one torch thread.

    Builds real models through :func:`mbnav.measure.timing.measure` (imported here: it imports
    torch), the timing function of ``benchmarks/bench_models.py``, so the notebook and the
    benchmark agree.
    """
    from mbnav.measure.timing import measure

    rows = []
    for n_kc in n_kcs:
        rows += measure(int(n_kc), n_pn=n_pn, kappa=kappa, batch=batch, n_items=n_stored,
                        repeats=repeats, number=number, threads=1)
    raw = pd.DataFrame(rows)
    raw["model"] = raw["model"].map(_label)
    raw["N_KC"] = raw["n_kc"].where(raw["model"] != "PerfectMemory")
    raw = raw[(raw["model"] != "PerfectMemory") | (raw["n_kc"] == n_kcs[0])]
    t = raw.pivot_table(index=["model", "N_KC"], columns="operation", values="us_per_image",
                        dropna=False, aggfunc="first").reset_index()
    t = t.dropna(subset=[c for c in ("novelty", "step") if c in t.columns], how="all")
    t.columns.name = None
    t = t.rename(columns={"encode": "encode (µs/image)", "novelty": "novelty (µs/image)",
                          "step": "encode + novelty (µs/image)"})
    t["N_KC"] = t["N_KC"].astype("Int64")
    return t.reset_index(drop=True)
