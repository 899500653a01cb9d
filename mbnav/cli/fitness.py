"""Command line of the fitness check: ``python -m mbnav.fitness --help`` and ``mbnav-fitness``
(options mirror ``mbnav.fitness.fitness``; the description is the first line of the package
docstring; the defaults of --alpha, --v-test, --success-radius and --start-noise are the app's
config under conf/experiment/world_fitness.yaml). A rerun with the same --out computes only the
cells that folder lacks."""

from __future__ import annotations

import argparse
import math
import re
import sys

import pandas as pd

from mbnav import DEFAULT_WORLD
from mbnav.cli.console import Parser, output_folder
from mbnav.config import FENCE, SEED_MAX, Int, Rule, check_kappa, fail, fence, invalid
from mbnav.fitness import __doc__ as _DOC
from mbnav.fitness.cells import CONTROLLERS, EXPERIMENT
from mbnav.fitness.check import check_routes, fitness

#: option -> (fence key, attribute): each numeric option is checked against
#: mbnav.config.rules.FENCE.
_FENCED = {"--trials": ("trials", "trials"), "--alpha": ("steering.alpha", "alpha"),
           "--v-test": ("trial.v_test", "v_test"), "--seed": ("seed", "seed"),
           "--success-radius": ("trial.success_radius", "success_radius"),
           "--familiarity-poses": ("familiarity_poses", "familiarity_poses"),
           "--n-kc": ("encoder.n_kc", "n_kc")}
_DEGREES = Rule(0.0, 180.0, unit="degrees")
_WORKERS = Int(1, 1024, "processes")


def _worlds() -> list[str]:
    from mbnav.sim.worlds import WORLDS

    return sorted(WORLDS)


def check_args(a: argparse.Namespace) -> None:
    """ValueError naming the option (``--v-test=0 is invalid: ...``) for the first bad value,
    the output folder included: all before any cell runs."""
    for option, (key, attr) in _FENCED.items():
        if getattr(a, attr) is not None:      # None: the config's
            fence(key, getattr(a, attr), option)
    check_kappa(a.kappa, a.n_kc, "--kappa", "--n-kc")
    for ws in a.world_seeds:
        fence("world.seed", ws, "--world-seeds")
    if a.start_noise is not None:
        metres, degrees = a.start_noise
        fence("noise.start_pose", metres, "--start-noise")
        _DEGREES.check("--start-noise", degrees)
    if a.workers is not None:                 # None: every core (mbnav.parallel)
        _WORKERS.check("--workers", a.workers)
    if a.world not in _worlds():
        raise fail("--world", a.world, f"one of {_worlds()}", as_typed=True)
    if "flyhash" in a.controllers:            # the model's memory, as mbnav.run checks it
        _check_memory(a)
    if a.out is not None:
        output_folder("--out", a.out)


def _check_memory(a: argparse.Namespace) -> None:
    """--n-kc small enough that the FlyHash model fits (``mbnav.config.validation.model_bytes``)."""
    from mbnav.config.validation import MAX_MODEL_BYTES, model_bytes
    from mbnav.fitness.cells import model_config

    cfg = model_config("flyhash", n_kc=a.n_kc, kappa=a.kappa, seed=a.seed, world=a.world)
    flat = {"encoder._target_": cfg.encoder._target_, "encoder.n_kc": a.n_kc,
            "encoder.fan_in": float(cfg.encoder.fan_in), "vision.size": cfg.vision.size,
            "vision.field_width": cfg.vision.field_width}
    need = model_bytes(flat)
    if need > MAX_MODEL_BYTES:
        raise fail("--n-kc", a.n_kc, f"small enough for memory: the model would need about "
                   f"{need / 2**30:.3g} GiB, the limit is {MAX_MODEL_BYTES / 2**30:.3g} GiB (at "
                   f"these sizes --n-kc <= {int(MAX_MODEL_BYTES / (need / a.n_kc))})")


def _check_route(route: str, world: str, world_seeds) -> None:
    """``check_routes`` for one ``--routes`` value, its error naming ``--routes``."""
    try:
        check_routes([route], world, world_seeds)
    except ValueError as err:
        m = re.match(r"^(\S+?)=(.*?) is invalid: (.*)$", str(err))
        if m is None:
            raise
        reason = m[3] if m[1] == "route" else f"{m[1]}={m[2]}: {m[3]}"
        raise invalid("--routes", route, reason, as_typed=True) from None


def _range(key: str) -> str:
    return FENCE[key].allowed("-")


def _defaults() -> dict:
    """The check's defaults from the app's config (conf/config.yaml under the experiment)."""
    from mbnav.experiment import compose

    cfg = compose([f"experiment={EXPERIMENT}"])
    return {"alpha": float(cfg.steering.alpha), "success_radius": float(cfg.trial.success_radius),
            "start_pose": float(cfg.noise.start_pose),
            "start_heading_deg": math.degrees(cfg.noise.start_heading)}


def parser(prog: str = "python -m mbnav.fitness") -> Parser:
    d = _defaults()
    ap = Parser(prog=prog, description=_DOC.split("\n")[0])
    ap.add_argument("--world-seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4],
                    metavar="SEED", help=f"world seeds to build, each an integer in "
                    f"[0, {SEED_MAX}] (default 0 1 2 3 4)")
    ap.add_argument("--routes", nargs="+", default=["paper", "dining_sofa"], metavar="ROUTE",
                    help="route names of the registry (mbnav.nav.routes: scripted, planned, a "
                    "world's trails) or waypoints 'x,y;x,y;...' (default paper dining_sofa)")
    ap.add_argument("--trials", type=int, default=10,
                    help=f"trials per controller per cell, {_range('trials')} (default 10)")
    ap.add_argument("--world", default=DEFAULT_WORLD,
                    help=f"world name, one of {', '.join(_worlds())} (default {DEFAULT_WORLD})")
    ap.add_argument("--alpha", type=float, default=None,
                    help=f"steering gain, {_range('steering.alpha')} (default: the config's "
                    f"steering.alpha, {d['alpha']:g}, the paper's alpha = 1)")
    ap.add_argument("--v-test", type=float, default=None,
                    help=f"test speed, {_range('trial.v_test')} (default: the config's "
                    "trial.v_test rule, 0.4 x the route's training speed)")
    ap.add_argument("--success-radius", type=float, default=None,
                    help=f"final distance counted as success, "
                    f"{_range('trial.success_radius')} (default: the config's "
                    f"trial.success_radius, {d['success_radius']:g})")
    ap.add_argument("--start-noise", type=float, nargs=2, default=None,
                    metavar=("METRES", "DEGREES"),
                    help=f"start-pose sd: position {_range('noise.start_pose')}, heading "
                    f"{_DEGREES.allowed()} (default: conf/experiment/{EXPERIMENT}.yaml's, "
                    f"{d['start_pose']:g} {d['start_heading_deg']:g})")
    ap.add_argument("--familiarity-poses", type=int, default=3,
                    help=f"poses of the rotational-familiarity diagnostic, "
                    f"{_range('familiarity_poses')}; 0 skips it (default 3)")
    ap.add_argument("--n-kc", type=int, default=16000,
                    help="FlyHash Kenyon cells, an integer >= 2 that fits in memory "
                    "(default 16000)")
    ap.add_argument("--kappa", type=float, default=0.5,
                    help="FlyHash sparsity in (0, 1), with 1 <= round(kappa * n_kc) <= "
                    "n_kc - 1 (default 0.5)")
    ap.add_argument("--workers", type=int, default=None,
                    help=f"processes, {_WORKERS.allowed()} (default: every core)")
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS,
                    metavar="CONTROLLER",
                    help=f"a subset of {', '.join(CONTROLLERS)} (default: all)")
    ap.add_argument("--seed", type=int, default=0,
                    help=f"seed of the FlyHash matrices and start noise, {_range('seed')} "
                    "(default 0)")
    ap.add_argument("--out", default=None,
                    help="folder for cells.csv, trials.csv, summary.csv, summary.md, the "
                    "figures and the finished cells; created if absent; a rerun computes only "
                    "the cells it lacks (default: nothing written)")
    return ap


def main(argv=None, prog: str = "python -m mbnav.fitness") -> pd.DataFrame:
    ap = parser(prog)
    a = ap.parse_args(argv)
    try:  # bad input gets one line; errors in the run itself keep their traceback
        check_args(a)
        for route in a.routes:
            _check_route(route, a.world, a.world_seeds)
    except ValueError as e:
        ap.error(str(e))
    try:
        return _run(a)
    except ValueError as e:                   # a folder of another check's parameters
        if not str(e).startswith("out="):
            raise
        ap.error(f"--{e}")


def console(argv: list[str] | None = None) -> int:
    """``mbnav-fitness``: ``python -m mbnav.fitness``, exit status 0 (``main`` returns a table)."""
    main(argv, prog="mbnav-fitness")
    return 0


def _run(a: argparse.Namespace) -> pd.DataFrame:
    return fitness(a.world_seeds, a.routes, a.trials, world=a.world, alpha=a.alpha,
                   v_test=a.v_test, success_radius=a.success_radius, n_kc=a.n_kc,
                   kappa=a.kappa, workers=a.workers, seed=a.seed, out=a.out,
                   familiarity_poses=a.familiarity_poses, controllers=a.controllers,
                   noise=None if a.start_noise is None else
                   {"start_pose": a.start_noise[0],
                    "start_heading": math.radians(a.start_noise[1])})


if __name__ == "__main__":
    main(sys.argv[1:])
