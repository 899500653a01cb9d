"""Physics settings: (v, ω) tracking against the cost of one control period.

    python benchmarks/bench_physics.py [--repeats 5] [--periods 100]

For each (physics step, solver iterations, friction model, static bodies) the table gives:

* tracking: the worst relative error of the travelled speed and of the yaw rate over the
  commands of tests/test_sim_robot.py (2 s of driving after 1 s of spin-up, flat floor), and
  that error as a fraction of the test's tolerance, max(10%·|command|, 0.01);
* cost: this thread's CPU time per 0.1 s control period in the apartment, driving a wavy path
  (median over ``repeats`` interleaved rounds of ``periods`` periods), and its ratio to the
  first row;
* trajectory: the largest distance (m) between the training path of the paper route under
  this setting and under the first row's.

The first row is an earlier default (24 steps of 1/240 s, 10 iterations, pyramid friction,
static bodies as PyBullet's fixed-base multibodies), the second the next default, and the third
today's: the second with the static world built as rigid bodies (mbnav.sim.build.RIGID_STATIC).
A last line says whether the second and third rows drive the same training path to the last bit.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import mbnav.sim.build as build
import mbnav.sim.simulation as simulation
from mbnav.nav import Vision, get_route, train
from mbnav.sim import Simulation

COMMANDS = [(0.2, 0.0), (0.414, 0.0), (0.166, 0.5), (0.166, -0.5), (0.1, 1.0), (0.0, 1.0),
            (0.0, -0.5), (0.33, 0.6)]
# (physics step, solver iterations, cone friction, static bodies as rigid bodies)
SETTINGS = [(1 / 240, 10, False, False), (1 / 120, 15, False, False), (1 / 120, 15, False, True),
            (1 / 120, 10, False, True), (1 / 120, 12, False, True), (1 / 120, 15, True, True),
            (1 / 60, 15, False, True)]


def _make(dt: float, iterations: int, cone: bool, rigid: bool, world: str) -> Simulation:
    old = simulation.SOLVER_ITERATIONS, simulation.CONE_FRICTION, build.RIGID_STATIC
    simulation.SOLVER_ITERATIONS, simulation.CONE_FRICTION = iterations, cone
    build.RIGID_STATIC = rigid
    try:
        return Simulation(0, world=world, physics_dt=dt)
    finally:
        simulation.SOLVER_ITERATIONS, simulation.CONE_FRICTION, build.RIGID_STATIC = old


def tracking(sim: Simulation) -> tuple[float, float]:
    """(worst relative error, worst error / test tolerance) over COMMANDS."""
    rel, tol = 0.0, 0.0
    for v, omega in COMMANDS:
        sim.reset(0.0, 0.0, 0.3)
        for _ in range(10):
            sim.step(v, omega)
        poses = [sim.pose()]
        for _ in range(20):
            sim.step(v, omega)
            poses.append(sim.pose())
        poses = np.array(poses)
        speed = np.hypot(*np.diff(poses[:, :2], axis=0).T).sum() / 2.0
        yaw = (np.unwrap(poses[:, 2])[-1] - poses[0, 2]) / 2.0
        for got, want in ((speed, v), (yaw, omega)):
            err = abs(got - want)
            tol = max(tol, err / max(0.1 * abs(want), 0.01))
            if want:
                rel = max(rel, err / abs(want))
    return rel, tol


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--periods", type=int, default=100)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: a quick check that it runs")
    a = ap.parse_args(argv)
    if a.smoke:
        a.repeats, a.periods = 1, 5
    route, vision = get_route("paper"), Vision()
    rows, sims = [], []
    for dt, it, cone, rigid in SETTINGS:
        with _make(dt, it, cone, rigid, "empty") as flat:
            rel, tol = tracking(flat)
        sim = _make(dt, it, cone, rigid, "apartment")
        sims.append((sim, train(sim, route, vision)))
        rows.append({"setting": f"1/{round(1 / dt)} s x {round(0.1 / dt)}, {it} it, "
                     + ("cone" if cone else "pyramid")
                     + (", rigid static" if rigid else ", multibody static"),
                     "rel": rel, "tol": tol, "cpu": []})
    for _ in range(a.repeats):  # interleaved, so every setting sees the same machine load
        for row, (sim, tr) in zip(rows, sims, strict=True):
            sim.reset(*tr.start)
            c0 = time.thread_time()
            for i in range(a.periods):
                sim.step(0.166, 0.4 * np.sin(i / 8))
            row["cpu"].append((time.thread_time() - c0) / a.periods * 1e3)
    ref_path = sims[0][1].path[:, 1:3]
    print("| setting | worst rel. error (v, ω) | / test tolerance | CPU ms per period "
          "| vs first row | training path shift (m) |")
    print("|---|---|---|---|---|---|")
    base = np.median(rows[0]["cpu"])
    for row, (sim, tr) in zip(rows, sims, strict=True):
        n = min(len(ref_path), len(tr.path))
        shift = float(np.abs(tr.path[:n, 1:3] - ref_path[:n]).max())
        cpu = float(np.median(row["cpu"]))
        print(f"| {row['setting']} | {row['rel']:.3f} | {row['tol']:.2f} | {cpu:.3f} "
              f"| {cpu / base:.2f} | {shift:.3f} |")
        sim.close()
    same = np.array_equal(sims[1][1].path, sims[2][1].path)
    print(f"\nrigid against multibody static bodies (rows 2 and 3): the same training path to the "
          f"last bit: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
