"""Speed of the mushroom-body models: encode and novelty times, measured on one thread.

``measure(n_kc)`` returns one row per (operation, model) with the median time of a call; the script
``benchmarks/bench_models.py`` prints them as a table, and a notebook can import the function:

    >>> rows = measure(1000, repeats=3, number=2)
    >>> sorted({r["operation"] for r in rows})
    ['encode', 'novelty', 'step']

Each row: operation ("encode": encoder on a batch; "novelty": readout on precomputed codes;
"step": MushroomBody.novelty on raw pixels, i.e. encode + novelty as in a control step), model,
n_kc, batch, n_items (stored views), us_per_call (wall time: the best over ``repeats`` of the
mean of ``number`` calls; on a shared machine the minimum is the least disturbed estimate),
us_per_image (us_per_call / batch), and cpu_us_per_call / cpu_us_per_image (the same in this
thread's CPU time, which leaves out waiting for a core).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch


def time_call(fn: Callable[[], object], repeats: int = 7, number: int = 20) -> float:
    """Best (minimum) over ``repeats`` of the mean wall time (µs) of ``number`` calls of ``fn``."""
    return time_calls({"fn": fn}, repeats, number)["fn"][0]


def time_calls(fns: dict, repeats: int = 7, number: int = 20) -> dict:
    """{name: (wall µs, cpu µs)} per call for several functions, timed interleaved.

    Each repeat times every function in turn (so a change in machine load affects all alike and
    ratios stay fair); each value is the best over ``repeats`` of the mean of ``number`` calls.
    cpu is this thread's CPU time (``time.thread_time``): on a shared machine it leaves out the
    time the process waited for a core, which wall time includes.
    """
    for fn in fns.values():
        fn()  # warm up (allocations, lazy caches)
    best = {name: [float("inf"), float("inf")] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            w0, c0 = time.perf_counter(), time.thread_time()
            for _ in range(number):
                fn()
            w1, c1 = time.perf_counter(), time.thread_time()
            best[name][0] = min(best[name][0], (w1 - w0) / number * 1e6)
            best[name][1] = min(best[name][1], (c1 - c0) / number * 1e6)
    return {name: tuple(v) for name, v in best.items()}


def _models(n_pn: int, n_kc: int, kappa: float, seed: int):
    """(name, encoder, readout) per timed model, built by ``mbnav.experiment.build_model``; the two
    FlyHash models share one encoder (timed once)."""
    from mbnav.experiment import build_model, compose

    fh = ["encoder=flyhash", f"encoder.n_kc={n_kc}", f"encoder.kappa={kappa}"]
    specs = {f"flyhash k={kappa:g}": fh, f"flyhash k={kappa:g} + MBON": [*fh, "readout=mbon"],
             "lsh": ["encoder=lsh", f"encoder.n_kc={n_kc}"],
             "perfect memory (euclidean)": ["encoder=perfect"]}
    mbs = {name: build_model(compose(o), n_pn, seed) for name, o in specs.items()}
    mbs[f"flyhash k={kappa:g} + MBON"].encoder = mbs[f"flyhash k={kappa:g}"].encoder
    return [(name, mb.encoder, mb.readout) for name, mb in mbs.items()]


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
                 "n_items": n_items, "us_per_call": wall, "us_per_image": wall / batch,
                 "cpu_us_per_call": cpu, "cpu_us_per_image": cpu / batch}
                for (op, name), (wall, cpu) in times.items()]
        rows.sort(key=lambda r: (["encode", "novelty", "step"].index(r["operation"]), r["model"]))
        return rows
    finally:
        torch.set_num_threads(old)


def format_table(rows: list[dict]) -> str:
    """A plain-text table of ``measure`` rows."""
    head = f"{'operation':<9} {'model':<28} {'n_kc':>6} {'batch':>5} {'items':>5} " \
           f"{'wall us/call':>12} {'us/image':>9} {'cpu us/call':>12} {'us/image':>9}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['operation']:<9} {r['model']:<28} {r['n_kc']:>6} {r['batch']:>5} "
                     f"{r['n_items']:>5} {r['us_per_call']:>12.1f} {r['us_per_image']:>9.1f} "
                     f"{r['cpu_us_per_call']:>12.1f} {r['cpu_us_per_image']:>9.1f}")
    return "\n".join(lines)
