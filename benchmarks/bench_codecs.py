"""Sizes and speed of the hash codecs against the entropy bound (a benchmark, not a test).

    python benchmarks/bench_codecs.py                        # route views from a fresh training run
    python benchmarks/bench_codecs.py --views outputs/.../training.npz --n-kc 1000 8000 32000

Hashes: FlyHash (κ = 0.05, 0.1, 0.5) and LSH of the route's training views ("route"), of the same
views with Gaussian pixel noise (σ = 10 grey levels, "noisy"), and random codes ("random": exactly
round(κ·N) ones, or Bernoulli(1/2) bits for LSH). Columns, in bits per item (headers and 4-byte
checksums included): bound N·H(κ) (κ = 1/2 for LSH), index list (the paper's uint16 CSR),
exact_k, golomb, packed bits; then exact_k and golomb over the bound, the fraction stored as
packed bits (dense fallback), and µs to encode + decode one hash (best of --repeats). Last, the
novelty of 25 stored items with and without a codec, and what decoding them every step would cost.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from mbnav import theory
from mbnav.models import LSH, FlyHash, StoredMemory
from mbnav.models.codecs import PACKED, make_codec

CODECS = ("index_list", "exact_k", "golomb")
KINDS = (("FlyHash κ=0.05", 0.05), ("FlyHash κ=0.1", 0.1), ("FlyHash κ=0.5", 0.5), ("LSH", 0.5))


def route_views(path: str | None, cache_dir: str | None) -> np.ndarray:
    """(25, 726) uint8 training views: a training.npz / run folder, or a fresh training drive."""
    if path:
        p = Path(path)
        with np.load(p / "training.npz" if p.is_dir() else p) as f:
            return f["views"]
    from hydra import compose, initialize_config_dir

    from mbnav.experiment import CONF_DIR, build_sim
    from mbnav.nav import Vision, get_route, train

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=["encoder=flyhash"])
    route = get_route(cfg.route.name)
    route = route.scaled(route.speed())
    sim = build_sim(cfg)
    try:
        return train(sim, route, Vision(**cfg.vision), cfg.trial.snapshot_interval,
                     cache_dir=cache_dir).views
    finally:
        sim.close()


def hashes(kind: str, kappa: float, n_kc: int, views: np.ndarray, source: str,
           rng: np.random.Generator) -> np.ndarray:
    if source == "random":
        if kind == "LSH":
            return rng.random((len(views), n_kc)) < 0.5
        return rng.random((len(views), n_kc)).argsort(axis=1) < round(kappa * n_kc)
    x = views.astype(np.float32)
    if source == "noisy":
        x = np.clip(x + rng.normal(0.0, 10.0, x.shape), 0, 255).astype(np.float32)
    enc = LSH(x.shape[1], n_kc, seed=0) if kind == "LSH" else FlyHash(x.shape[1], n_kc, kappa,
                                                                       seed=0)
    return enc(torch.from_numpy(x)).numpy()


def best_us(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return 1e6 * best


def row(kind, kappa, n_kc, source, codes, repeats) -> dict:
    out = {"source": source, "code": kind, "N_KC": n_kc, "k": float(codes.sum(1).mean()),
           "bound": n_kc * theory.entropy(kappa), "packed bits": 8 * ((n_kc + 7) // 8)}
    for name in CODECS:
        c = make_codec(name, n_kc)
        blobs = [c.encode(code) for code in codes]
        assert all((c.decode(b) == code).all() for b, code in zip(blobs, codes, strict=True))
        out[name] = float(np.mean([8 * len(b) for b in blobs]))
        out[f"{name} packed"] = float(np.mean([bool(b[0] & PACKED) for b in blobs]))
        if name != "index_list":
            out[f"{name} µs"] = best_us(lambda c=c: c.decode(c.encode(codes[0])), repeats)
    return out


def print_table(rows: list[dict]) -> None:
    head = (f"{'source':<7}{'code':<15}{'N_KC':>6}{'k':>8}{'bound':>9}{'CSR':>9}{'exact_k':>9}"
            f"{'golomb':>9}{'packed':>8}{'ex/bd':>7}{'go/bd':>7}{'fallback':>10}{'ex µs':>7}"
            f"{'go µs':>7}")
    print(head)
    for r in rows:
        fb = f"{r['exact_k packed']:.0%}/{r['golomb packed']:.0%}"
        print(f"{r['source']:<7}{r['code']:<15}{r['N_KC']:>6}{r['k']:>8.0f}{r['bound']:>9.0f}"
              f"{r['index_list']:>9.0f}{r['exact_k']:>9.0f}{r['golomb']:>9.0f}"
              f"{r['packed bits']:>8}{r['exact_k'] / r['bound']:>7.3f}"
              f"{r['golomb'] / r['bound']:>7.3f}{fb:>10}{r['exact_k µs']:>7.0f}"
              f"{r['golomb µs']:>7.0f}")


def novelty_cost(views: np.ndarray, n_kc: int, repeats: int) -> None:
    enc = FlyHash(views.shape[1], n_kc, 0.05, seed=0)
    stored, query = enc(views), enc(views[:2])
    for codec in ("none", "exact_k", "golomb"):
        mem = StoredMemory(codec=codec)
        mem.learn(stored)
        us = best_us(lambda m=mem: m.novelty(query), repeats)
        decode = best_us(lambda m=mem: (setattr(m, "_cache", None), m.items()), repeats)
        held = mem.compressed_bits() or mem.size_bits()
        print(f"  codec={codec:<8} novelty (2 views, {len(views)} items) {us:7.1f} µs/step   "
              f"stored {held:>8,} bits   decoded cache {mem.items().nbytes:,} bytes   "
              f"decoding all items {decode:7.0f} µs")


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-kc", type=int, nargs="+", default=[1000, 8000, 32000])
    parser.add_argument("--views", default=None, help="training.npz or a run folder")
    parser.add_argument("--cache-dir", default=None, help="training cache for a fresh drive")
    parser.add_argument("--sources", nargs="+", default=["random", "route", "noisy"])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--smoke", action="store_true",
                        help="tiny sizes: a quick check that it runs")
    args = parser.parse_args(argv)
    if args.smoke:
        args.n_kc, args.sources, args.repeats = [1000], ["random"], 2
    torch.set_num_threads(1)
    views = route_views(args.views, args.cache_dir)
    rng = np.random.default_rng(0)
    rows = [row(kind, kappa, n_kc, source, hashes(kind, kappa, n_kc, views, source, rng),
                args.repeats)
            for source in args.sources for n_kc in args.n_kc for kind, kappa in KINDS]
    print(f"{len(views)} hashes per row, bits per item (header + checksum included)")
    print_table(rows)
    print("\nstored memory, FlyHash κ=0.05:")
    for n_kc in args.n_kc:
        print(f" N_KC={n_kc}")
        novelty_cost(views, n_kc, args.repeats)
    return rows


if __name__ == "__main__":
    main()
