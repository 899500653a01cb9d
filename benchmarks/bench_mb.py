"""The mushroom-body step against a naive reference written here, and FlyHash against LSH.

    python benchmarks/bench_mb.py [--n-kc 32000] [--kappa 0.05] [--repeats 9] [--number 20]

The MB step of the closed loop: encode the left and right fields (a uint8 batch of 2 views of
726 pixels) and compute their novelty against 25 stored views. Five ways, timed interleaved in
one run on one thread:

* naive: the paper's method as it reads, written in this file: a dense float32 weight matrix
  product, k-WTA by a full ``np.argsort`` (of the keys a·N_KC + priority, so ties go to the
  higher priority), Hamming novelty as the count of differing bits of unpacked bool codes
  (Euclidean on the pixels for perfect memory);
* package: ``MushroomBody.novelty``, the closed loop's call: for FlyHash one fused compiled
  call from pixels to packed codes and novelties (``flyhash_novelty`` of mbnav.models.kernels);
* plain: ``MushroomBody(..., fast_path=False).novelty``: the encoder's compiled codes kernel
  (the same sums, k-WTA to bool codes), then the stored memory's packing and popcount;
* previous: the package's path before the compiled kernel (a float64 sparse mat-vec of two
  packed images, numpy k-WTA and numpy popcount), written here;
* LSH: the same step with the LSH encoder at equal N_KC.

The naive step's codes and novelties are checked equal to the package's (fused and plain)
first. Each value is the median over ``repeats`` interleaved rounds of the mean of ``number``
calls, as wall time and as this thread's CPU time (which leaves out waiting for a core on a
shared machine).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread for numpy's BLAS too (set before importing it)

import argparse  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from mbnav.models import LSH, FlyHash, MushroomBody, PerfectMemory, StoredMemory  # noqa: E402
from mbnav.models.distances import pack_bits  # noqa: E402
from mbnav.models.kwta import kwta  # noqa: E402

N_PN = 726


class NaiveFlyHash:
    """y = kWTA_k(W·x) with W dense float32 (N_KC, N_PN) and a full argsort for k-WTA (of the
    keys a·N_KC + priority, so ties go to the higher priority)."""

    def __init__(self, enc: FlyHash):
        self.w = enc.to_dense().numpy()  # (N_KC, N_PN) float32 0/1
        self.k, self.priority = enc.k, enc.priority.numpy()

    def __call__(self, x: np.ndarray) -> np.ndarray:
        a = x.astype(np.float32) @ self.w.T  # (B, N_KC), exact: integers below 2**24
        key = a.astype(np.int64) * a.shape[1] + self.priority  # distinct per row
        order = np.argsort(key, axis=1)  # ascending: the last k win
        out = np.zeros(a.shape, bool)
        np.put_along_axis(out, order[:, -self.k:], True, axis=1)
        return out


class PreviousFlyHash:
    """The package's path before the compiled kernel, kept here for comparison: two images per
    float64 sparse CSR mat-vec (torch.mv) of x0 + 2**16 x1, then numpy k-WTA
    (:func:`mbnav.models.kwta.kwta`); novelty by numpy XOR + bitwise_count."""

    def __init__(self, enc: FlyHash):
        p = enc.projection
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "sparse CSR support is beta"
            self.w = torch.sparse_csr_tensor(p.indptr, p.indices,
                                             torch.ones(p.indices.numel(), dtype=torch.float64),
                                             size=(p.n_kc, p.n_pn))
        self.k, self.priority = enc.k, enc.priority.numpy()

    def __call__(self, x: np.ndarray) -> np.ndarray:
        xd = x.astype(np.float64)
        s = torch.mv(self.w, torch.from_numpy(xd[0] + 65536.0 * xd[1])).numpy().astype(np.int32)
        a = np.stack([s & 0xFFFF, s >> 16])
        return kwta(a, self.k, self.priority, integer=True)


def previous_hamming(q: np.ndarray, stored_packed: np.ndarray) -> np.ndarray:
    x = np.bitwise_xor(pack_bits(q)[:, None, :], stored_packed[None, :, :])
    return np.bitwise_count(x).sum(axis=2, dtype=np.int64).min(axis=1).astype(np.float32)


def naive_hamming(q: np.ndarray, stored: np.ndarray) -> np.ndarray:
    """min over stored bool codes of the number of differing bits: (B,) float32."""
    return (q[:, None, :] != stored[None, :, :]).sum(axis=2).min(axis=1).astype(np.float32)


def naive_euclidean(q: np.ndarray, stored: np.ndarray) -> np.ndarray:
    diff = q[:, None, :].astype(np.float64) - stored[None, :, :].astype(np.float64)
    return np.sqrt((diff * diff).sum(axis=2)).min(axis=1).astype(np.float32)


def median_times(fns: dict, repeats: int, number: int) -> dict:
    """{name: (wall µs, cpu µs)}: medians over interleaved rounds of the mean of number calls."""
    for fn in fns.values():
        fn()
    runs = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            w0, c0 = time.perf_counter(), time.thread_time()
            for _ in range(number):
                fn()
            runs[name].append(((time.perf_counter() - w0) / number * 1e6,
                               (time.thread_time() - c0) / number * 1e6))
    return {name: tuple(np.median(np.array(v), axis=0)) for name, v in runs.items()}


def setup(n_kc: int, kappa: float, seed: int = 0) -> tuple[dict, dict]:
    """(functions to time, consistency checks) for one N_KC."""
    rng = np.random.default_rng(seed)
    views = rng.integers(0, 256, (25, N_PN), dtype=np.uint8)
    x = rng.integers(0, 256, (2, N_PN), dtype=np.uint8)
    fh, lsh = FlyHash(N_PN, n_kc, kappa=kappa, seed=seed), LSH(N_PN, n_kc, seed=seed)
    mbs = {name: MushroomBody(enc, StoredMemory())
           for name, enc in (("flyhash", fh), ("lsh", lsh), ("perfect", PerfectMemory(N_PN)))}
    mbs["plain"] = MushroomBody(fh, StoredMemory(), fast_path=False)
    for mb in mbs.values():
        mb.learn(views)
    naive, previous = NaiveFlyHash(fh), PreviousFlyHash(fh)
    stored = naive(views)
    stored_packed = pack_bits(stored)
    fns = {
        "naive encode": lambda: naive(x),
        "naive step": lambda: naive_hamming(naive(x), stored),
        "naive step, perfect memory": lambda: naive_euclidean(x, views),
        "previous encode": lambda: previous(x),
        "previous step": lambda: previous_hamming(previous(x), stored_packed),
        "FlyHash encode": lambda: fh(x),
        "LSH encode": lambda: lsh(x),
        "FlyHash step": lambda: mbs["flyhash"].novelty(x),
        "FlyHash step, plain path": lambda: mbs["plain"].novelty(x),
        "LSH step": lambda: mbs["lsh"].novelty(x),
        "perfect-memory step": lambda: mbs["perfect"].novelty(x),
    }
    checks = {
        "codes": np.array_equal(naive(x), fh(x).numpy()),
        "novelty": np.array_equal(naive_hamming(naive(x), stored), fns["FlyHash step"]().numpy()),
        "plain": np.array_equal(fns["FlyHash step, plain path"]().numpy(),
                                fns["FlyHash step"]().numpy()),
        "fused": mbs["flyhash"].fused_novelty(x) is not None,
        "previous": np.array_equal(previous(x), fh(x).numpy()),
        "perfect": np.array_equal(naive_euclidean(x, views), fns["perfect-memory step"]().numpy()),
    }
    return fns, checks


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-kc", type=int, default=32000)
    ap.add_argument("--kappa", type=float, default=0.05)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--number", type=int, default=20)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: a quick check that it runs")
    a = ap.parse_args(argv)
    if a.smoke:
        a.n_kc, a.repeats, a.number = 2000, 2, 2
    torch.set_num_threads(1)
    load = os.getloadavg()
    fns, checks = setup(a.n_kc, a.kappa)
    if not all(checks.values()):
        raise SystemExit(f"naive and package results differ: {checks}")
    t = median_times(fns, a.repeats, a.number)
    print(f"N_KC={a.n_kc}, κ={a.kappa}, batch 2 (left, right), 25 stored views, one thread; "
          f"median of {a.repeats} interleaved rounds of {a.number} calls; load average "
          f"{load[0]:.1f} (start) {os.getloadavg()[0]:.1f} (end) on {os.cpu_count()} cores\n")
    print("| operation | wall µs | CPU µs |")
    print("|---|---|---|")
    for name, (wall, cpu) in t.items():
        print(f"| {name} | {wall:.1f} | {cpu:.1f} |")
    print("\nnaive, plain path and package (fused call) give identical codes and novelties: "
          "yes\n")
    ratios = {
        "MB step: naive / package (target >= 100x)": ("naive step", "FlyHash step", 100),
        "encode: naive / package": ("naive encode", "FlyHash encode", None),
        "MB step: plain path / package": ("FlyHash step, plain path", "FlyHash step", None),
        "MB step: previous path / package": ("previous step", "FlyHash step", None),
        "encode: LSH / FlyHash (target >= 10x)": ("LSH encode", "FlyHash encode", 10),
        "MB step: LSH / FlyHash (target >= 10x)": ("LSH step", "FlyHash step", 10),
    }
    out = {"times": t}
    for label, (num, den, target) in ratios.items():
        rw, rc = t[num][0] / t[den][0], t[num][1] / t[den][1]
        verdict = "" if target is None else f" ({'met' if min(rw, rc) >= target else 'MISSED'})"
        print(f"{label}: {rw:.1f}x wall, {rc:.1f}x CPU{verdict}")
        out[label] = (rw, rc)
    step = t["FlyHash step"]
    print(f"MB step {step[0]:.0f} µs wall, {step[1]:.0f} µs CPU (target <= 300 µs: "
          f"{'met' if step[1] <= 300 else 'MISSED'} on CPU time)")
    return out


if __name__ == "__main__":
    main()
