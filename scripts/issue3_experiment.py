"""Issue 3's reported experiment: embodied route following on the paper route.

Conditions (α = 1, v_test = 0.4·v_train, success = final distance < 2 m, world seeds 0, 1, 2 in
turn):
  perfect memory (20 noisy trials), blind ω = 0 (20), memory of a different route (20: trained on
  ROUTES["living"], tested from the paper route's start), FlyHash κ = 0.1 and 0.5 and LSH at
  N_KC ∈ {250, 1000, 4000, 16000, 32000} (--trials-hash each, W drawn from the trial's seed).
Noise in every trial (conf/config.yaml's defaults): start σ = 5 cm per axis and 0.035 rad (2°),
ω σ = 0.02 rad/s per control period, no pixel noise.
Also runs the rotational-familiarity diagnostic (world seed 0, every second snapshot pose, heading
offsets −30°..30°) for perfect memory, FlyHash κ = 0.1 / 0.5 and LSH at N_KC = 16000, saving
<out>/familiarity_<model>.png and printing the mean steering signal at ±15°.

    python scripts/issue3_experiment.py [--trials-hash 10] [--workers 2] [--out outputs/issue3]

Writes <out>/trials.json (one row per trial) and prints the markdown table that
docs/issue3_experiment.md holds.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np

NOISE = dict(motor=0.02, image=0.0, start_pose=0.05, start_heading=0.035)
N_KCS = (250, 1000, 4000, 16000, 32000)
_CACHE: dict = {}


def _setup(world_seed: int, cache_dir: str):
    from mbnav.nav import Vision, get_route, train
    from mbnav.sim import Simulation

    if world_seed not in _CACHE:
        sim, vision = Simulation(world_seed), Vision()
        paper = train(sim, get_route("paper"), vision, cache_dir=cache_dir)
        living = train(sim, get_route("living"), vision, cache_dir=cache_dir)
        _CACHE[world_seed] = (sim, vision, paper, living)
    return _CACHE[world_seed]


def _model(encoder: str, n_kc: int, kappa: float, seed: int):
    from mbnav.models import LSH, FlyHash, MushroomBody, PerfectMemory, StoredMemory

    if encoder == "perfect":
        enc = PerfectMemory(726)
    elif encoder == "lsh":
        enc = LSH(726, n_kc, seed=seed)
    else:
        enc = FlyHash(726, n_kc, kappa=kappa, seed=seed)
    return MushroomBody(enc, StoredMemory())


def run_one(job: dict) -> dict:
    import torch

    from mbnav.nav import V_TEST, Noise, run_trial

    torch.set_num_threads(1)
    sim, vision, paper, living = _setup(job["world_seed"], job["cache_dir"])
    training = paper
    if job["condition"] == "other_route":
        training = dataclasses.replace(paper, views=living.views)
    model = _model(job["encoder"], job["n_kc"], job["kappa"], job["seed"])
    alpha = 0.0 if job["condition"] == "blind" else 1.0
    t0 = time.perf_counter()
    res = run_trial(sim, model, training, vision=vision, v_test=V_TEST, alpha=alpha,
                    noise=Noise(**NOISE), rng=np.random.default_rng(1000 + job["seed"]))
    return {**job, **res.summary(), "wall_s": time.perf_counter() - t0}


def jobs(n_control: int, n_hash: int, cache_dir: str) -> list[dict]:
    out = []

    def add(condition, encoder, n_kc, kappa, n):
        for i in range(n):
            out.append(dict(condition=condition, encoder=encoder, n_kc=n_kc, kappa=kappa, seed=i,
                            world_seed=i % 3, cache_dir=cache_dir))

    add("perfect", "perfect", 0, 0.0, n_control)
    add("blind", "perfect", 0, 0.0, n_control)
    add("other_route", "perfect", 0, 0.0, n_control)
    for n_kc in N_KCS:
        add("flyhash_k0.1", "flyhash", n_kc, 0.1, n_hash)
        add("flyhash_k0.5", "flyhash", n_kc, 0.5, n_hash)
        add("lsh", "lsh", n_kc, 0.0, n_hash)
    return out


def table(rows: list[dict]) -> str:
    from collections import defaultdict

    groups = defaultdict(list)
    for r in rows:
        groups[(r["condition"], r["n_kc"])].append(r)
    lines = ["| condition | N_KC | successes | rate | median final distance (m) | "
             "median coverage | mean collisions |", "|---|---|---|---|---|---|---|"]
    for (cond, n_kc), rs in groups.items():
        s = sum(r["success"] for r in rs)
        fd = np.median([r["final_distance"] for r in rs])
        cov = np.median([r["coverage"] for r in rs])
        col = np.mean([r["n_collisions"] for r in rs])
        lines.append(f"| {cond} | {n_kc or '-'} | {s}/{len(rs)} | {s / len(rs):.0%} | {fd:.2f} | "
                     f"{cov:.2f} | {col:.1f} |")
    return "\n".join(lines)


def diagnostic(out: Path) -> str:
    """Rotational familiarity per encoder; returns a markdown table of the signal at ±15°."""
    import torch

    from mbnav.nav.familiarity import plot_rotational_familiarity, rotational_familiarity

    torch.set_num_threads(1)
    sim, vision, paper, _ = _setup(0, str(out / "cache"))
    offs = np.arange(-30, 31, 5)
    poses = paper.snapshot_poses[::2]
    lines = ["| model | signal at −15° | signal at +15° | poses with the right sign at ±15° |",
             "|---|---|---|---|"]
    for name, (enc, n_kc, kappa) in {"perfect": ("perfect", 0, 0.0),
                                     "flyhash_k0.1_16000": ("flyhash", 16000, 0.1),
                                     "flyhash_k0.5_16000": ("flyhash", 16000, 0.5),
                                     "lsh_16000": ("lsh", 16000, 0.0)}.items():
        r = rotational_familiarity(_model(enc, n_kc, kappa, 0), sim, paper, poses, offs, vision)
        plot_rotational_familiarity(r, out / f"familiarity_{name}.png", name)
        lo, hi = r["signal"][:, list(offs).index(-15)], r["signal"][:, list(offs).index(15)]
        ok = np.mean(np.concatenate([lo < 0, hi > 0]))
        lines.append(f"| {name} | {lo.mean():+.2f} | {hi.mean():+.2f} | {ok:.0%} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials-control", type=int, default=20)
    ap.add_argument("--trials-hash", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="outputs/issue3")
    ap.add_argument("--smoke", action="store_true", help="one trial per control: checks it runs")
    a = ap.parse_args()
    if a.smoke:
        a.trials_control, a.trials_hash, a.workers = 1, 0, 1
    if not 1 <= a.workers <= 2:
        raise SystemExit(f"workers={a.workers} is invalid: must be 1 or 2")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = jobs(a.trials_control, a.trials_hash, str(out / "cache"))
    for ws in (0, 1, 2):  # train once per world seed before forking workers
        _setup(ws, str(out / "cache"))
    _CACHE.clear()
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(a.workers) as pool:
        rows = list(pool.imap(run_one, todo, chunksize=2))
    tmp = out / f".trials.{os.getpid()}.json"
    tmp.write_text(json.dumps(rows, indent=1))
    os.replace(tmp, out / "trials.json")
    print(table(rows))
    print()
    print(diagnostic(out))
    print(f"\n{len(rows)} trials in {time.perf_counter() - t0:.0f} s with {a.workers} workers")


if __name__ == "__main__":
    main()
