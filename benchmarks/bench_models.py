"""Speed of the mushroom-body models on one thread (a benchmark, not a test).

    python benchmarks/bench_models.py [--n-kc 1000 32000] [--repeats 7] [--smoke]

Prints encode / novelty / step times for FlyHash, LSH and perfect memory, then the two speed
targets, measured in the same run: FlyHash encoding of a batch of 2 at N_KC = 32,000, κ = 0.05 at
least 10× faster than LSH; novelty over 25 stored 32,000-bit items at most 100 µs per query.
"""

from __future__ import annotations

import argparse

import torch

from mbnav.measure.timing import format_table, measure


def _pick(rows, op, model_prefix, n_kc):
    return next(r for r in rows if r["operation"] == op and r["model"].startswith(model_prefix)
                and r["n_kc"] == n_kc)


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-kc", type=int, nargs="+", default=[1000, 32000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--number", type=int, default=20)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes: checks that it runs")
    args = parser.parse_args(argv)
    if args.smoke:
        args.n_kc, args.repeats, args.number = [32000], 1, 1
    torch.set_num_threads(1)
    rows = []
    for n_kc in args.n_kc:
        rows += measure(n_kc, repeats=args.repeats, number=args.number)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread")
    print(format_table(rows))
    if 32000 in args.n_kc:
        print()
        for clock, key in (("wall", "us_per_call"), ("cpu", "cpu_us_per_call")):
            fh = _pick(rows, "encode", "flyhash", 32000)[key]
            lsh = _pick(rows, "encode", "lsh", 32000)[key]
            nov = _pick(rows, "novelty", "flyhash k=0.05", 32000)
            per_query = nov[key] / nov["batch"]
            step = _pick(rows, "step", "flyhash k=0.05", 32000)[key]
            print(f"[{clock}] FlyHash vs LSH encode, batch 2, N_KC=32000: {fh:.0f} us vs "
                  f"{lsh:.0f} us -> FlyHash {lsh / fh:.1f}x faster (target >= 10x: "
                  f"{'met' if lsh / fh >= 10 else 'MISSED'})")
            print(f"[{clock}] Hamming novelty over 25 stored 32000-bit items: {per_query:.1f} us "
                  f"per query (target <= 100 us: {'met' if per_query <= 100 else 'MISSED'})")
            print(f"[{clock}] FlyHash + stored memory, novelty of a (left, right) pair from "
                  f"pixels: {step:.0f} us")
    return rows


if __name__ == "__main__":
    main()
