"""``python -m mbnav.diagnose``: rotational familiarity of several models at the route's views.

Each model (a list of ``mbnav.run`` overrides, e.g. ``"encoder=lsh encoder.n_kc=16000"``) is built
by :func:`mbnav.run.build_model` from the app's config, learns the route's views in one world, and
:func:`mbnav.nav.familiarity.rotational_familiarity` turns the camera in place at every
``--every``-th snapshot pose by each heading offset. The table gives, per model, the mean steering
signal s = (d_L − d_R)/(d_L + d_R) at −15° and +15° and the fraction of (pose, ±15°) where its sign
turns the robot back (s < 0 when turned right, s > 0 when turned left).
``<out>/familiarity_<model>.png`` plots novelty and signal against the offset.

    python -m mbnav.diagnose [--world-seed 0] [--route paper] [--every 2] [--out DIR]
        [--models "encoder=perfect" "encoder=flyhash encoder.n_kc=16000 encoder.kappa=0.1" ...]
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

#: The models of docs/controls.md's diagnostic table: name -> overrides.
MODELS = {
    "perfect": "encoder=perfect",
    "flyhash_k0.1_16000": "encoder=flyhash encoder.n_kc=16000 encoder.kappa=0.1",
    "flyhash_k0.5_16000": "encoder=flyhash encoder.n_kc=16000 encoder.kappa=0.5",
    "lsh_16000": "encoder=lsh encoder.n_kc=16000",
}
OFFSETS_DEG = tuple(range(-30, 31, 5))


def diagnose(models: dict[str, str], world_seed: int = 0, route: str = "paper", every: int = 2,
             out: str | Path | None = None) -> str:
    """The markdown table of the module docstring; figures into ``out`` when given."""
    import torch

    from mbnav.nav import Vision, get_route, train
    from mbnav.nav.familiarity import plot_rotational_familiarity, rotational_familiarity
    from mbnav.run import _cache_dir, build_model, build_sim, compose

    if every < 1:
        raise ValueError(f"every={every} is invalid: must be >= 1")
    torch.set_num_threads(1)
    base = compose([f"world.seed={world_seed}", f"route.name={route}"])
    vision = Vision(**base.vision)
    offs = np.asarray(OFFSETS_DEG)
    lines = ["| model | signal at −15° | signal at +15° | poses with the right sign at ±15° |",
             "|---|---|---|---|"]
    with build_sim(base) as sim:
        training = train(sim, get_route(route), vision, cache_dir=_cache_dir(base))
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
            lines.append(f"| {name} | {lo.mean():+.2f} | {hi.mean():+.2f} | {ok:.0%} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(prog="python -m mbnav.diagnose",
                                 description=__doc__.splitlines()[0].split(": ", 1)[1])
    ap.add_argument("--world-seed", type=int, default=0)
    ap.add_argument("--route", default="paper")
    ap.add_argument("--every", type=int, default=2, help="every n-th snapshot pose")
    ap.add_argument("--models", nargs="+", default=None,
                    help="each a quoted list of overrides (default: the four of docs/controls.md)")
    ap.add_argument("--out", default=None, help="folder for familiarity_<model>.png")
    a = ap.parse_args(argv)
    models = MODELS if a.models is None else {re.sub(r"[^\w.=-]+", "_", m): m for m in a.models}
    table = diagnose(models, a.world_seed, a.route, a.every, a.out)
    print(table)
    return table


if __name__ == "__main__":
    main()
