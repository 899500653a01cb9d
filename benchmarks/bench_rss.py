"""Resident memory over many closed-loop trials in one worker (a leak check, not a test).

    python benchmarks/bench_rss.py [--trials 1000] [--duration 6] [--n-kc 32000]

One process builds one simulation and the paper route's training views, then runs ``trials``
test trials in a row, as a sweep job does (mbnav.run): each trial builds a fresh FlyHash
(κ = 0.05, encoder seed = trial number) with a stored-memory readout, learns the views and
drives for ``duration`` seconds (default: the whole route) with motor and image noise. The
resident set size (VmRSS of /proc/self/status) is read after every trial; the table prints it
at a few trial counts, and the verdict compares the last trial's RSS with the RSS after the
warm-up trials (``--warmup``, default 10): flat means within 10%.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from mbnav.models import FlyHash, MushroomBody, StoredMemory
from mbnav.nav import Noise, Vision, get_route, run_trial, train
from mbnav.sim import Simulation


def rss_mib() -> float:
    """Resident set size of this process now, MiB (Linux /proc)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS line in /proc/self/status")


def run(trials: int, duration: float | None, n_kc: int, warmup: int) -> list[float]:
    """RSS (MiB) after each of ``trials`` trials; prints the curve and the verdict."""
    torch.set_num_threads(1)
    route, vision = get_route("paper"), Vision()
    noise = Noise(motor=0.05, image=2.0)
    rss, t0 = [], time.perf_counter()
    with Simulation(0) as sim:
        training = train(sim, route, vision)
        before = rss_mib()
        for i in range(trials):
            model = MushroomBody(FlyHash(vision.n_pn, n_kc, kappa=0.05, seed=i), StoredMemory())
            run_trial(sim, model, training, vision=vision, v_test=0.4 * route.speed(), alpha=1.0,
                      duration=duration, noise=noise, rng=np.random.default_rng([0, i]))
            rss.append(rss_mib())
            if (i + 1) % max(1, trials // 10) == 0:
                print(f"  {i + 1} trials: {rss[-1]:.1f} MiB, {time.perf_counter() - t0:.0f} s",
                      flush=True)
    wall = time.perf_counter() - t0
    marks = sorted({1, warmup, *range(0, trials + 1, max(1, trials // 10))} - {0})
    print(f"RSS (MiB) after n trials, one worker, FlyHash N_KC={n_kc} + stored memory; "
          f"{'whole route' if duration is None else f'{duration:g} s'} per trial; "
          f"{wall:.0f} s wall for {trials} trials; RSS before the first trial {before:.1f}\n")
    print("| trials | RSS MiB | vs trial " + str(warmup) + " |")
    print("|---|---|---|")
    ref = rss[min(warmup, trials) - 1]
    for n in marks:
        if n <= trials:
            print(f"| {n} | {rss[n - 1]:.1f} | {rss[n - 1] / ref - 1:+.1%} |")
    growth = rss[-1] / ref - 1
    print(f"\nlast vs trial {warmup}: {growth:+.1%} (target within 10%: "
          f"{'met' if abs(growth) <= 0.10 else 'MISSED'}); max over trials {warmup}..{trials}: "
          f"{max(rss[min(warmup, trials) - 1:]):.1f} MiB")
    return rss


def main(argv=None) -> list[float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=None,
                    help="seconds of driving per trial (default: the whole route)")
    ap.add_argument("--n-kc", type=int, default=32000)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: a quick check that it runs")
    a = ap.parse_args(argv)
    if a.smoke:
        a.trials, a.duration, a.n_kc, a.warmup = 3, 1.0, 500, 1
    return run(a.trials, a.duration, a.n_kc, a.warmup)


if __name__ == "__main__":
    main()
