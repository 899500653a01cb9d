"""LSH's MB step three ways, per N_KC: float32 signs, the exact signs by the BLAS and a recount,
the exact signs by the compiled int8 pass (the default).

    python benchmarks/bench_lsh.py [--n-kc 1000 4000 8000 16000 32000] [--repeats 9] [--number 10]

The closed loop's MB step: the LSH codes of the left and right fields (a uint8 batch of 2 views
of 726 pixels) and their least Hamming distance to 25 stored views (``MushroomBody.novelty``),
with

* float32: ``LSH(..., exact_signs=False)``, the float32 product's signs (machine-dependent);
* exact, BLAS: the float32 product, then :func:`mbnav.models.projections.exact_positive`'s
  recount of the entries within its error bound (the exact method before the compiled pass);
* exact, int8 (default): ``LSH(...)``, :meth:`DenseGaussianProjection.signs`.

All three are timed interleaved in one process on one thread (median over ``repeats`` rounds of
the mean of ``number`` calls, this thread's CPU time ``time.thread_time`` and wall time). The
images are random uint8 and smooth random walks (like the blurred fields); the two exact paths'
codes are checked equal first. The table also gives the fraction of (image, KC) entries that
the int8 pass left to its second stage (the int8 plane of W's rounding error), to its third
(the exact float64 products) and to math.fsum.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread for numpy's BLAS too (set before importing it)

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from mbnav.models import LSH, MushroomBody, StoredMemory  # noqa: E402

N_PN = 726


def pairs(n: int, seed: int = 0) -> list[np.ndarray]:
    """n (2, N_PN) uint8 pairs: half uniform random, half smooth random walks."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        if i % 2 == 0:
            out.append(rng.integers(0, 256, (2, N_PN), dtype=np.uint8))
        else:
            walk = np.cumsum(rng.integers(-6, 7, (2, N_PN)), axis=1) + rng.integers(40, 200, (2, 1))
            out.append(np.clip(walk, 0, 255).astype(np.uint8))
    return out


class BlasExact:
    """The LSH encoder with the exact signs by the BLAS product and exact_positive's recount."""

    binary, kappa = True, 0.5

    def __init__(self, enc: LSH):
        self.enc, self.n_pn, self.n_out = enc, enc.n_pn, enc.n_out

    def __call__(self, x):
        xt = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))
        return self.enc.projection.exact_positive(xt, self.enc.projection(xt))

    def weight_bits(self) -> int:
        return self.enc.weight_bits()


def median_times(fns: dict, inputs: list, repeats: int, number: int) -> dict:
    """{name: (cpu ms, wall ms)}: medians over interleaved rounds of the mean of number calls
    (cycling through the inputs)."""
    for fn in fns.values():
        fn(inputs[0])
    runs = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            c0, w0 = time.thread_time(), time.perf_counter()
            for k in range(number):
                fn(inputs[k % len(inputs)])
            runs[name].append(((time.thread_time() - c0) / number * 1e3,
                               (time.perf_counter() - w0) / number * 1e3))
    return {name: tuple(np.median(np.array(v), axis=0)) for name, v in runs.items()}


def one(n_kc: int, repeats: int, number: int, seed: int = 0) -> dict:
    fast = LSH(N_PN, n_kc, seed=seed)
    plain = LSH(N_PN, n_kc, seed=seed, exact_signs=False)
    plain.projection.weight = fast.projection.weight  # one W in memory for all three
    blas = BlasExact(fast)
    views = np.concatenate(pairs(13, seed + 1))[:25]
    mbs = {"float32": MushroomBody(plain, StoredMemory()),
           "exact, BLAS": MushroomBody(blas, StoredMemory()),
           "exact, int8": MushroomBody(fast, StoredMemory())}
    for mb in mbs.values():
        mb.learn(views)
    inputs = pairs(8, seed + 2)
    counts, entries = np.zeros(3, np.int64), 0
    for x in inputs:
        if not np.array_equal(fast(x).numpy(), blas(x).numpy()):
            raise SystemExit(f"N_KC={n_kc}: the two exact paths differ")
        counts += fast.projection.last_counts
        entries += x.shape[0] * n_kc
    fns = {name: (lambda x, mb=mb: mb.novelty(x)) for name, mb in mbs.items()}
    t = median_times(fns, inputs, repeats, number)
    return {"times": t, "stage2": counts.sum() / entries, "stage3": counts[1:].sum() / entries,
            "fsum": counts[2] / entries}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-kc", type=int, nargs="+", default=[1000, 4000, 8000, 16000, 32000])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--number", type=int, default=10)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: a quick check that it runs")
    a = ap.parse_args(argv)
    if a.smoke:
        a.n_kc, a.repeats, a.number = [1000], 2, 2
    torch.set_num_threads(1)
    load = os.getloadavg()
    res = {n: one(n, a.repeats, a.number) for n in a.n_kc}
    print(f"LSH MB step (2 uint8 views, 25 stored, Hamming), one thread; median of {a.repeats} "
          f"interleaved rounds of {a.number} calls; load average {load[0]:.1f} (start) "
          f"{os.getloadavg()[0]:.1f} (end) on {os.cpu_count()} cores; CPU ms (wall ms)\n")
    print("| N_KC | float32 | exact, BLAS | exact, int8 (default) | int8 / float32 (CPU) | "
          "int8 / exact BLAS (CPU) | to stage 2 | to stage 3 | to math.fsum |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, r in res.items():
        t = r["times"]
        cell = {k: f"{v[0]:.2f} ({v[1]:.2f})" for k, v in t.items()}
        print(f"| {n} | {cell['float32']} | {cell['exact, BLAS']} | {cell['exact, int8']} | "
              f"{t['exact, int8'][0] / t['float32'][0]:.3f} | "
              f"{t['exact, int8'][0] / t['exact, BLAS'][0]:.3f} | {r['stage2']:.2%} | "
              f"{r['stage3']:.3%} | {r['fsum']:.4%} |")
    return res


if __name__ == "__main__":
    main()
