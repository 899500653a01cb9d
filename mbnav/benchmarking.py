"""Speed of the mushroom-body models: encode and novelty times, measured on one thread.

``measure(n_kc)`` returns one row per (operation, model) with the median time of a call; the script
``benchmarks/bench_models.py`` prints them as a table, and a notebook can import the function:

    >>> rows = measure(1000, repeats=3, number=2)  # doctest: +SKIP
    >>> sorted({r["operation"] for r in rows})  # doctest: +SKIP
    ['encode', 'novelty', 'step']

Each row: operation ("encode": encoder on a batch; "novelty": readout on precomputed codes;
"step": MushroomBody.novelty on raw pixels, i.e. encode + novelty as in a control step), model,
n_kc, batch, n_items (stored views), us_per_call (the best over ``repeats`` of the mean of
``number`` calls: on a shared machine the minimum is the least disturbed estimate), us_per_image
(us_per_call / batch).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch


def time_call(fn: Callable[[], object], repeats: int = 7, number: int = 20) -> float:
    """Best (minimum) over ``repeats`` of the mean wall time (µs) of ``number`` calls of ``fn``."""
    return time_calls({"fn": fn}, repeats, number)["fn"]


def time_calls(fns: dict[str, Callable[[], object]], repeats: int = 7, number: int = 20
               ) -> dict[str, float]:
    """Like :func:`time_call` for several functions, interleaved: each repeat times every function
    in turn, so a change in machine load affects all of them alike and ratios stay fair."""
    for fn in fns.values():
        fn()  # warm up (allocations, lazy caches)
    best = {name: float("inf") for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / number * 1e6)
    return best


def _models(n_pn: int, n_kc: int, kappa: float, seed: int):
    from mbnav.models import LSH, MBON, FlyHash, PerfectMemory, StoredMemory

    fh = FlyHash(n_pn, n_kc, kappa=kappa, seed=seed)
    lsh = LSH(n_pn, n_kc, seed=seed)
    pm = PerfectMemory(n_pn)
    return [
        (f"flyhash k={kappa:g}", fh, StoredMemory()),
        (f"flyhash k={kappa:g} + MBON", fh, MBON(n_kc)),
        ("lsh", lsh, StoredMemory()),
        ("perfect memory (euclidean)", pm, StoredMemory()),
    ]


def measure(n_kc: int, *, n_pn: int = 726, kappa: float = 0.05, batch: int = 2,
            n_items: int = 25, seed: int = 0, repeats: int = 7, number: int = 20,
            threads: int | None = 1) -> list[dict]:
    """Time encoding, novelty and a whole model step at one N_KC (see the module docstring).

    ``threads``: torch threads during the measurement (restored afterwards); None leaves it.
    Inputs are random uint8 views, as the vision pipeline produces.
    """
    from mbnav.models import MushroomBody

    old = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        rng = np.random.default_rng(seed)
        train = rng.integers(0, 256, (n_items, n_pn), dtype=np.uint8)
        query = rng.integers(0, 256, (batch, n_pn), dtype=np.uint8)
        jobs, encoded = {}, set()
        for name, enc, readout in _models(n_pn, n_kc, kappa, seed):
            mb = MushroomBody(enc, readout)
            mb.learn(train)
            codes = enc(query)
            if id(enc) not in encoded:  # an encoder shared by two models is timed once
                encoded.add(id(enc))
                jobs[("encode", name)] = lambda e=enc: e(query)
            jobs[("novelty", name)] = lambda r=readout, c=codes: r.novelty(c)
            jobs[("step", name)] = lambda m=mb: m.novelty(query)
        times = time_calls(jobs, repeats, number)
        rows = [{"operation": op, "model": name, "n_kc": n_kc, "batch": batch,
                 "n_items": n_items, "us_per_call": us, "us_per_image": us / batch}
                for (op, name), us in times.items()]
        rows.sort(key=lambda r: (["encode", "novelty", "step"].index(r["operation"]), r["model"]))
        return rows
    finally:
        torch.set_num_threads(old)


def format_table(rows: list[dict]) -> str:
    """A plain-text table of ``measure`` rows."""
    head = f"{'operation':<9} {'model':<28} {'n_kc':>6} {'batch':>5} {'items':>5} " \
           f"{'us/call':>10} {'us/image':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['operation']:<9} {r['model']:<28} {r['n_kc']:>6} {r['batch']:>5} "
                     f"{r['n_items']:>5} {r['us_per_call']:>10.1f} {r['us_per_image']:>10.1f}")
    return "\n".join(lines)
