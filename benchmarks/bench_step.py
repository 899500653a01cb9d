"""Closed-loop step timing per phase, measured inside real test runs of the paper route.

    python benchmarks/bench_step.py [--n-kc 32000] [--render-sizes 48 64] [--repeats 5] [--smoke]
    python benchmarks/bench_step.py --worlds apartment_textured apartment   # both apartments
    python benchmarks/bench_step.py --static rigid multibody   # static bodies: today's and before

One step = render (TinyRenderer at ``render_size``²) + physics (12 substeps of 1/120 s) + vision
(33², blur, fields) + the MB step: encode L and R + novelty against the 25 stored codes. FlyHash
with a stored memory takes the fused call (one compiled call from pixels to novelties, as the
closed loop does): its row gives the MB step only; the "plain path" row (``fast_path=False``)
splits it into encode and novelty. Each row times the
steps of whole :func:`mbnav.nav.run_trial` runs of the paper route (the robot really follows the
route, so the camera sees what a trial sees), through thin timing wrappers around the simulation,
the vision pipeline and the model. The phases are timed in this thread's CPU time
(``time.thread_time``: a shared machine's waits for a core are left out); ``step CPU`` and
``step wall`` are the CPU and wall time from one physics step to the next (the phases plus the
loop's own bookkeeping), p95 is over the steps of one run. The machine is shared and noisy, so
every row is timed in ``repeats`` runs, interleaved with the other rows, and the table gives the
median over runs of each column, with the range of the wall step over runs.

``--worlds`` times each world in the same run (default: the default world, the textured
apartment). ``--static rigid multibody`` builds each world twice, its static bodies as rigid
bodies (today's default, :data:`mbnav.sim.build.RIGID_STATIC`) and as fixed-base multibodies
(before), and interleaves the runs of both, so the ratio of their steps comes from one run. A
second table times the flat apartment's render alone at the paper route's poses with its bodies
created small first (the default, :func:`mbnav.sim.build.build`) and as listed, and checks that
both give the same pixels.

Runs on one thread (torch and OpenCV). Every render size gets its own simulation and training
views, in the same run, so the rows compare like with like.
"""

from __future__ import annotations

import argparse
import os
import time

import cv2
import numpy as np
import pybullet as p
import torch

import mbnav.sim.build as build_module
from mbnav import DEFAULT_WORLD
from mbnav.experiment import build_model, compose
from mbnav.models import MushroomBody
from mbnav.nav import Vision, get_route, run_trial, train
from mbnav.nav.route import PAPER_ALPHA
from mbnav.sim import Simulation, make_world
from mbnav.sim.build import build
from mbnav.sim.camera import Camera

PHASES = ("render", "physics", "vision", "encode", "novelty", "mb")


class _Clock:
    """CPU seconds (this thread) per phase, and the wall and CPU time of each whole step."""

    def __init__(self):
        self.total = dict.fromkeys(PHASES, 0.0)
        self.steps: list[float] = []
        self.steps_cpu: list[float] = []
        self._last: tuple[float, float] | None = None

    def add(self, phase: str, t0: float) -> float:
        now = time.thread_time()
        self.total[phase] += now - t0
        return now

    def end_step(self) -> None:
        now = (time.perf_counter(), time.thread_time())
        if self._last is not None:
            self.steps.append(now[0] - self._last[0])
            self.steps_cpu.append(now[1] - self._last[1])
        self._last = now

    def new_trial(self) -> None:
        self._last = None


class _TimedSim:
    def __init__(self, sim, clock: _Clock):
        self._sim, self._clock = sim, clock

    def __getattr__(self, name):
        return getattr(self._sim, name)

    def render(self):
        t0 = time.thread_time()
        rgb = self._sim.render()
        self._clock.add("render", t0)
        return rgb

    def step(self, v, omega, **wheels):      # wheel_gain, wheel_offset: the wheels' noise
        t0 = time.thread_time()
        hits = self._sim.step(v, omega, **wheels)
        self._clock.add("physics", t0)
        self._clock.end_step()
        return hits


class _TimedVision:
    def __init__(self, vision: Vision, clock: _Clock):
        self._vision, self._clock = vision, clock

    def fields(self, rgb):
        t0 = time.thread_time()
        f = self._vision.fields(rgb)
        self._clock.add("vision", t0)
        return f


class _TimedModel:
    """The model's novelty as the MB step, split into encode (encoder) and novelty (readout)
    where the model takes the plain path."""

    def __init__(self, model: MushroomBody, clock: _Clock):
        self._model, self._clock = model, clock

    def reset(self):
        self._model.reset()

    def learn(self, views):
        self._model.learn(views)

    def novelty(self, x):
        t0 = time.thread_time()
        d = self._model.fused_novelty(x) if self._model.fast_path else None
        if d is not None:
            self._clock.add("mb", t0)
            return d
        codes = self._model.encode(x)
        t1 = self._clock.add("encode", t0)
        d = self._model.readout.novelty(codes)
        self._clock.add("mb", t0)
        self._clock.add("novelty", t1)
        return d


def _overrides(n_kc: int) -> dict:
    """{row name: config overrides of its model}."""
    n = f"encoder.n_kc={n_kc}"
    return {"perfect memory": ["encoder=perfect"],
            f"FlyHash κ=0.05 N={n_kc}": ["encoder=flyhash", "encoder.kappa=0.05", n],
            f"FlyHash κ=0.05 N={n_kc}, plain path": ["encoder=flyhash", "encoder.kappa=0.05", n],
            f"FlyHash κ=0.1 N={n_kc}": ["encoder=flyhash", "encoder.kappa=0.1", n],
            f"LSH N={n_kc}": ["encoder=lsh", n],
            "InfoMax on pixels": ["encoder=perfect", "readout=infomax"]}


def _models(n_kc: int) -> dict:
    out = {name: build_model(compose(o), 726, seed=0) for name, o in _overrides(n_kc).items()}
    for name, model in out.items():
        model.fast_path = not name.endswith("plain path")
    return out


def time_trial(sim, training, vision, model) -> dict:
    """One timed test run: mean ms per step for each phase and the whole step, the step's p95,
    and the run's final distance."""
    clock = _Clock()
    tsim, tvis, tmodel = _TimedSim(sim, clock), _TimedVision(vision, clock), _TimedModel(model,
                                                                                        clock)
    res = run_trial(tsim, tmodel, training, vision=tvis, v_test=0.4 * training.route.speed(),
                    alpha=PAPER_ALPHA)
    row = {k: v / len(res.v) * 1e3 for k, v in clock.total.items()}
    steps = np.asarray(clock.steps) * 1e3
    row["step"], row["p95"] = float(steps.mean()), float(np.percentile(steps, 95))
    row["step_cpu"] = float(np.mean(clock.steps_cpu) * 1e3)
    row["final_distance"] = res.summary()["final_distance"]
    return row


def time_rows(sims: dict, vision, models: dict, repeats: int) -> dict:
    """{(sim label, model name): median over ``repeats`` interleaved runs of each column, plus
    the step's range over runs}; ``sims`` maps a label to (simulation, training)."""
    for sim, training in sims.values():
        for model in models.values():  # warm-up: caches, the CSR view, allocator
            run_trial(sim, model, training, vision=vision, v_test=0.4 * training.route.speed(),
                      alpha=PAPER_ALPHA)
    runs = {(label, name): [] for label in sims for name in models}
    for _ in range(repeats):
        for (label, name), rs in runs.items():
            sim, training = sims[label]
            rs.append(time_trial(sim, training, vision, models[name]))
    out = {}
    for name, rs in runs.items():
        out[name] = {k: float(np.median([r[k] for r in rs])) for k in rs[0]}
        out[name]["range"] = (min(r["step"] for r in rs), max(r["step"] for r in rs))
    return out


def render_order(size: int, poses, rounds: int = 5) -> dict:
    """Median ms per render at ``poses`` for each creation order, and whether the images match."""
    world, cams = make_world("apartment", 0), {}
    for small_first in (True, False):
        client = p.connect(p.DIRECT)
        build(client, world, small_first=small_first)
        cams[small_first] = (client, Camera(client, size))
    times, images = {True: [], False: []}, {}
    for _ in range(rounds):  # interleaved, so both orders see the same machine load
        for key, (_, cam) in cams.items():
            t0 = time.thread_time()
            images[key] = np.stack([cam.render(*q) for q in poses])
            times[key].append((time.thread_time() - t0) / len(poses) * 1e3)
    for client, _ in cams.values():
        p.disconnect(client)
    return {"small_first": float(np.median(times[True])),
            "as_listed": float(np.median(times[False])),
            "identical": bool(np.array_equal(images[True], images[False]))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-kc", type=int, default=32000)
    ap.add_argument("--render-sizes", type=int, nargs="+", default=[48, 64],
                    help="TinyRenderer sizes to compare (the default camera renders 48²)")
    ap.add_argument("--repeats", type=int, default=5, help="timed test runs per row")
    ap.add_argument("--worlds", nargs="+", default=[DEFAULT_WORLD],
                    help="worlds to time (e.g. apartment_textured apartment)")
    ap.add_argument("--static", nargs="+", default=["rigid"], choices=["rigid", "multibody"],
                    help="how static bodies are built (rigid: today's default)")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: checks that it runs")
    a = ap.parse_args()
    if a.smoke:
        a.n_kc, a.render_sizes, a.repeats, a.static = 500, [48], 1, ["rigid", "multibody"]
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    route, vision = get_route("paper"), Vision()
    print(f"ms per closed-loop step in test runs of the paper route, median of {a.repeats} "
          "interleaved runs (one thread); phases and 'step CPU' in this thread's CPU time, "
          f"'step wall' in wall time; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores\n")
    print("| world | render size | static bodies | model | render | physics | vision | encode L+R "
          "| novelty | MB step | step CPU | step wall | wall range | p95 wall "
          "| final distance (m) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    ratios = []
    for world, size in ((w, s) for s in a.render_sizes for w in a.worlds):
        sims = {}
        for static in a.static:
            build_module.RIGID_STATIC = static == "rigid"
            try:
                sim = Simulation(0, render_size=size, world=world)
            finally:
                build_module.RIGID_STATIC = True
            sims[static] = (sim, train(sim, route, vision))
        training = sims[a.static[0]][1]
        rows = time_rows(sims, vision, _models(a.n_kc), a.repeats)
        for (static, name), r in rows.items():
            lo, hi = r["range"]
            cells = ["fused" if k in ("encode", "novelty") and r["encode"] == 0 < r["mb"]
                     else f"{r[k]:.3f}" for k in PHASES]
            print(f"| {world} | {size} | {static} | {name} | " + " | ".join(cells)
                  + f" | **{r['step_cpu']:.3f}** | {r['step']:.3f} | {lo:.2f}–{hi:.2f} "
                  f"| {r['p95']:.3f} "
                  f"| {r['final_distance']:.2f} |")
        if len(sims) == 2:
            for name in _overrides(a.n_kc):
                rig, mul = rows[("rigid", name)], rows[("multibody", name)]
                same = rig["final_distance"] == mul["final_distance"]
                ratios.append(f"{world} {size}² {name}: step rigid / multibody "
                              f"{rig['step_cpu'] / mul['step_cpu']:.2f}, physics "
                              f"{rig['physics'] / mul['physics']:.2f}, same final distance: "
                              f"{'yes' if same else 'NO'}")
        for sim, _ in sims.values():
            sim.close()
    if ratios:
        print("\nIn the same run (CPU time, medians):\n")
        print("\n".join(f"- {r}" for r in ratios))
    print("\nrender alone at the paper route's poses in the flat apartment (whose boxes are "
          "bodies: the creation order matters), CPU ms (median of 5 interleaved rounds)\n")
    print("| render size | small first (default) | as listed | ratio | same pixels |")
    print("|---|---|---|---|---|")
    for size in a.render_sizes:
        r = render_order(size, [tuple(q) for q in training.path[::3, 1:4]])
        print(f"| {size} | {r['small_first']:.3f} | {r['as_listed']:.3f} | "
              f"{r['as_listed'] / r['small_first']:.2f}x | {'yes' if r['identical'] else 'NO'} |")
    with Simulation(0) as sim:
        training = train(sim, route, vision)
        model = _models(a.n_kc)["perfect memory"]
        kw = dict(vision=vision, v_test=0.4 * route.speed(), alpha=PAPER_ALPHA)
        run_trial(sim, model, training, **kw)  # warm-up
        t0 = time.perf_counter()
        s = run_trial(sim, model, training, **kw).summary()
    print(f"\nperfect-memory test run of the paper route (render {sim.camera.size}²): "
          f"{time.perf_counter() - t0:.2f} s wall, {s['steps']} steps, "
          f"final distance {s['final_distance']:.2f} m")


if __name__ == "__main__":
    main()
