"""``python -m mbnav.diagnose``: rotational familiarity of several models at the route's views.

Each model (a list of ``mbnav.run`` overrides, e.g. ``"encoder=lsh encoder.n_kc=16000"``) is built
by :func:`mbnav.experiment.build_model` from the app's config,
learns the route's views in one world, and
:func:`mbnav.nav.familiarity.rotational_familiarity` turns the camera in place at every
``--every``-th snapshot pose by each heading offset. The table gives, per model, the mean steering
signal s = (d_L − d_R)/(d_L + d_R) at −15° and +15° and the fraction of (pose, ±15°) where its sign
turns the robot back (s < 0 when turned right, s > 0 when turned left).
``<out>/familiarity_<model>.png`` plots novelty and signal against the offset.

    python -m mbnav.diagnose [--world-seed 0] [--route paper] [--every 2] [--out DIR]
        [--models "encoder=perfect" "encoder=flyhash encoder.n_kc=16000 encoder.kappa=0.1" ...]

Every option is checked before the world is built (bad input: one line, exit status 2).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from mbnav.cli.console import Parser, output_folder
from mbnav.config import Int

#: The models of docs/controls.md's diagnostic table: name -> overrides.
MODELS = {
    "perfect": "encoder=perfect",
    "flyhash_k0.1_16000": "encoder=flyhash encoder.n_kc=16000 encoder.kappa=0.1",
    "flyhash_k0.5_16000": "encoder=flyhash encoder.n_kc=16000 encoder.kappa=0.5",
    "lsh_16000": "encoder=lsh encoder.n_kc=16000",
}
OFFSETS_DEG = tuple(range(-30, 31, 5))
HEADER = ("model", "signal at −15°", "signal at +15°", "poses with the right sign at ±15°")
EVERY = Int(1, 1000, "snapshot poses")


def format_table(rows: list[tuple[str, float, float, float]]) -> str:
    """The Markdown table (``DataFrame.to_markdown``) of (model, mean signal at −15°, at +15°,
    fraction with the right sign) rows: signals as ``+0.12``, the fraction as ``83%``."""
    text = [(name, f"{lo:+.2f}", f"{hi:+.2f}", f"{ok:.0%}") for name, lo, hi, ok in rows]
    return pd.DataFrame(text, columns=list(HEADER), dtype=object).to_markdown(
        index=False, tablefmt="github", disable_numparse=True, stralign="left")


def diagnose(models: dict[str, str], world_seed: int = 0, route: str = "paper", every: int = 2,
             out: str | Path | None = None) -> str:
    """The markdown table of the module docstring; figures into ``out`` when given."""
    import torch

    from mbnav.experiment import build_model, build_route, build_sim, cache_dir, compose
    from mbnav.nav import Vision, train
    from mbnav.nav.familiarity import plot_rotational_familiarity, rotational_familiarity

    EVERY.check("every", every)
    torch.set_num_threads(1)
    base = compose([f"world.seed={world_seed}", f"route.name={route}"])
    vision = Vision(**base.vision)
    offs = np.asarray(OFFSETS_DEG)
    rows = []
    with build_sim(base) as sim:
        training = train(sim, build_route(base), vision, cache_dir=cache_dir(base))
        poses = training.snapshot_poses[::every]
        for name, overrides in models.items():
            cfg = compose([*overrides.split(), f"world.seed={world_seed}"])
            model = build_model(cfg, int(vision.size * vision.field_width), cfg.seed)
            r = rotational_familiarity(model, sim, training, poses, offs, vision)
            if out is not None:
                Path(out).mkdir(parents=True, exist_ok=True)
                plot_rotational_familiarity(r, Path(out) / f"familiarity_{name}.png", name)
            lo, hi = r["signal"][:, list(offs).index(-15)], r["signal"][:, list(offs).index(15)]
            ok = np.mean(np.concatenate([lo < 0, hi > 0]))
            rows.append((name, float(lo.mean()), float(hi.mean()), float(ok)))
    return format_table(rows)


def main(argv: list[str] | None = None) -> str:
    from mbnav.config import SEED_MAX, fail, fence
    from mbnav.nav.routes import RANDOM, route_names

    ap = Parser(prog="python -m mbnav.diagnose",
                description=__doc__.splitlines()[0].split(": ", 1)[1].capitalize())
    ap.add_argument("--world-seed", type=int, default=0,
                    help=f"world seed, an integer in [0, {SEED_MAX}] (default 0)")
    ap.add_argument("--route", default="paper",
                    help="a scripted, planned or trail route (mbnav.nav.routes; default paper)")
    ap.add_argument("--every", type=int, default=2,
                    help=f"every n-th snapshot pose, n in [1, {EVERY.high:g}] (default 2)")
    ap.add_argument("--models", nargs="+", default=None,
                    help="each a quoted list of mbnav.run overrides (default: the four of "
                    "docs/controls.md)")
    ap.add_argument("--out", default=None,
                    help="folder for familiarity_<model>.png (default: no figures)")
    a = ap.parse_args(argv)
    try:
        fence("world.seed", a.world_seed, "--world-seed")
        EVERY.check("--every", a.every)
        if a.route not in set(route_names()) - {RANDOM}:
            raise fail("--route", a.route, f"one of {sorted(set(route_names()) - {RANDOM})}",
                       as_typed=True)
        if a.out is not None:
            output_folder("--out", a.out)
        if a.models is not None:
            from mbnav.config.validation import validate
            from mbnav.experiment import compose

            for m in a.models:
                try:
                    validate(compose([*m.split(), f"world.seed={a.world_seed}"]))
                except ValueError:
                    raise
                except Exception as err:     # Hydra / OmegaConf: an unknown group or key
                    raise fail("--models", m, "mbnav.run overrides ("
                               f"{' '.join(str(err).split())[:200]})") from None
    except ValueError as err:
        ap.error(str(err))
    models = MODELS if a.models is None else {re.sub(r"[^\w.=-]+", "_", m): m for m in a.models}
    table = diagnose(models, a.world_seed, a.route, a.every, a.out)
    print(table)
    return table


if __name__ == "__main__":
    main(sys.argv[1:])
