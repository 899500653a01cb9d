"""Closed-loop step timing per phase, and a perfect-memory test run of the paper route.

    python benchmarks/bench_step.py [--n-kc 32000] [--steps 200]

One step = render (64² TinyRenderer) + physics (24 substeps of 1/240 s) + vision (33², blur, fields)
+ encode L and R + novelty against the 25 stored codes. Runs on one thread (torch and OpenCV).
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np
import torch

from mbnav.models import LSH, FlyHash, MushroomBody, PerfectMemory, StoredMemory
from mbnav.nav import V_TEST, Vision, get_route, run_trial, train
from mbnav.sim import Simulation


def _phases(sim, vision, model, steps: int) -> dict:
    t = dict(render=0.0, physics=0.0, vision=0.0, encode=0.0, novelty=0.0)
    sim.reset(*get_route("paper").start)
    for _ in range(steps):
        a = time.perf_counter()
        rgb = sim.render()
        b = time.perf_counter()
        f = vision.fields(rgb)
        c = time.perf_counter()
        codes = model.encode(np.stack([f["left"], f["right"]]))
        d = time.perf_counter()
        nov = model.readout.novelty(codes).numpy()
        e = time.perf_counter()
        sim.step(0.1, 0.2 * float(nov[1] - nov[0]) / max(float(nov.sum()), 1e-9))
        g = time.perf_counter()
        t["render"] += b - a
        t["vision"] += c - b
        t["encode"] += d - c
        t["novelty"] += e - d
        t["physics"] += g - e
    return {k: v / steps * 1e3 for k, v in t.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-kc", type=int, default=32000)
    ap.add_argument("--steps", type=int, default=200)
    a = ap.parse_args()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    sim, vision = Simulation(0), Vision()
    tr = train(sim, get_route("paper"), vision)
    models = {
        "perfect": MushroomBody(PerfectMemory(726), StoredMemory()),
        f"flyhash k=0.05 N={a.n_kc}": MushroomBody(FlyHash(726, a.n_kc, kappa=0.05),
                                                   StoredMemory()),
        f"flyhash k=0.1 N={a.n_kc}": MushroomBody(FlyHash(726, a.n_kc, kappa=0.1), StoredMemory()),
        f"lsh N={a.n_kc}": MushroomBody(LSH(726, a.n_kc), StoredMemory()),
    }
    print(f"per-step time in ms ({a.steps} steps, one thread)\n")
    print("| model | render | physics | vision | encode L+R | novelty | total |")
    print("|---|---|---|---|---|---|---|")
    for name, m in models.items():
        m.reset()
        m.learn(tr.views)
        _phases(sim, vision, m, 10)  # warm-up
        p = _phases(sim, vision, m, a.steps)
        print(f"| {name} | " + " | ".join(f"{p[k]:.3f}" for k in p) + f" | {sum(p.values()):.3f} |")
    t0 = time.perf_counter()
    res = run_trial(sim, models["perfect"], tr, vision=vision, v_test=V_TEST, alpha=1.0)
    s = res.summary()
    print(f"\nperfect-memory test run of the paper route: {time.perf_counter() - t0:.2f} s wall, "
          f"{s['steps']} steps, final distance {s['final_distance']:.2f} m")
    sim.close()


if __name__ == "__main__":
    main()
