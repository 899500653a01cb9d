"""Command line of the fitness check: ``python -m mbnav.fitness --help`` (options mirror
``mbnav.fitness.fitness``; the description is the first line of the package docstring)."""

from __future__ import annotations

import argparse
import math
import sys

import pandas as pd

from mbnav import DEFAULT_WORLD
from mbnav.checks import Int, Rule, check_kappa, fence
from mbnav.fitness import __doc__ as _DOC
from mbnav.fitness.cells import CONTROLLERS
from mbnav.fitness.check import fitness
from mbnav.fitness.routes import check_routes


class _Parser(argparse.ArgumentParser):
    """argparse with errors in one line (no usage block): ``<prog>: error: <message>``."""

    def error(self, message: str):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


#: option -> (fence key, attribute): each numeric option is checked against mbnav.checks.FENCE.
_FENCED = {"--trials": ("trials", "trials"), "--alpha": ("steering.alpha", "alpha"),
           "--v-test": ("trial.v_test", "v_test"), "--seed": ("seed", "seed"),
           "--success-radius": ("trial.success_radius", "success_radius"),
           "--familiarity-poses": ("familiarity_poses", "familiarity_poses"),
           "--n-kc": ("encoder.n_kc", "n_kc")}


_DEGREES = Rule(0.0, 180.0, unit="degrees")


def check_args(a: argparse.Namespace) -> None:
    """ValueError naming the option (``--v-test=0 is invalid: ...``) for the first bad value."""
    for option, (key, attr) in _FENCED.items():
        fence(key, getattr(a, attr), option)
    check_kappa(a.kappa, a.n_kc, "--kappa", "--n-kc")
    for ws in a.world_seeds:
        fence("world.seed", ws, "--world-seeds")
    metres, degrees = a.start_noise
    fence("noise.start_pose", metres, "--start-noise")
    _DEGREES.check("--start-noise", degrees)
    if a.workers is not None:                 # None: every core (mbnav.parallel)
        Int(1, 1024).check("--workers", a.workers)


def main(argv=None) -> pd.DataFrame:
    ap = _Parser(prog="python -m mbnav.fitness", description=_DOC.split("\n")[0])
    ap.add_argument("--world-seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--routes", nargs="+", default=["paper", "dining_sofa"],
                    help="scripted (mbnav.nav.ROUTES) or planned (mbnav.nav.planner."
                    "WAYPOINT_ROUTES) route names, or waypoints 'x,y;x,y;...'")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--world", default=DEFAULT_WORLD)
    ap.add_argument("--alpha", type=float, default=3.97)
    ap.add_argument("--v-test", type=float, default=None)
    ap.add_argument("--success-radius", type=float, default=2.0)
    ap.add_argument("--start-noise", type=float, nargs=2, default=[0.05, 2.0],
                    metavar=("METRES", "DEGREES"), help="start-pose sd: position, heading")
    ap.add_argument("--familiarity-poses", type=int, default=3, help="0 skips the diagnostic")
    ap.add_argument("--n-kc", type=int, default=16000)
    ap.add_argument("--kappa", type=float, default=0.5)
    ap.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="folder for tables and figures")
    a = ap.parse_args(argv)
    try:  # bad input gets one line; errors in the run itself keep their traceback
        check_args(a)
        check_routes(a.routes, a.world, a.world_seeds)
    except ValueError as e:
        ap.error(str(e))
    return fitness(a.world_seeds, a.routes, a.trials, world=a.world, alpha=a.alpha,
                   v_test=a.v_test, success_radius=a.success_radius, n_kc=a.n_kc,
                   kappa=a.kappa, workers=a.workers, seed=a.seed, out=a.out,
                   familiarity_poses=a.familiarity_poses, controllers=a.controllers,
                   noise={"start_pose": a.start_noise[0],
                          "start_heading": math.radians(a.start_noise[1])})


if __name__ == "__main__":
    main()
