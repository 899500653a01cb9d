"""Render size and resize interpolation: cost and views against the authors' pipeline.

    python benchmarks/bench_image_pipeline.py [--world-seed 0] [--route paper] [--every 2]
    python benchmarks/bench_image_pipeline.py --world apartment_textured --texel-size 0.02
    python benchmarks/bench_image_pipeline.py --smoke          # tiny: 2 pipelines, 5 poses

The authors rendered 256x256 frames and resized them to 33x33 with ``cv2.resize``'s default
bilinear interpolation (``vision.interpolation=linear``), which reads about 2x2 of every 7.8x7.8
block of pixels, so fine texture aliases. The package's default renders 48x48 and averages blocks
(``area``). For poses along the route's training path this prints, per pipeline
(``camera.render_size`` x ``vision.interpolation``): the render time, and how far its views lie
from the authors' (mean absolute grey-level difference of the blurred 33x33 views and of the
unblurred ones, and their mean correlation), and the flicker (mean absolute change of the
unblurred view between two poses 1 cm apart along the heading). The first row is the reference.
``--world`` and its ``--texel-size`` / ``--texture-contrast`` measure a textured world: TinyRenderer
samples its textures at the nearest texel, so the flicker column is where aliasing shows.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pandas as pd

from mbnav import DEFAULT_WORLD
from mbnav.nav import Vision, get_route, train
from mbnav.sim import Simulation

PIPELINES = [(256, "linear"), (48, "area"), (40, "area"), (36, "area"), (33, "area"),
             (64, "linear"), (96, "linear"), (132, "linear"), (256, "area")]


def _views(size: int, interpolation: str, poses: np.ndarray, world_seed: int,
           world: str = DEFAULT_WORLD, options: dict | None = None):
    blurred, sharp = Vision(interpolation=interpolation), Vision(interpolation=interpolation,
                                                                 blur=1)
    with Simulation(world_seed, render_size=size, world=world, world_options=options) as sim:
        t0 = time.perf_counter()
        imgs = [sim.render_at(*p) for p in poses]
        ms = (time.perf_counter() - t0) / len(poses) * 1e3
        step = [sim.render_at(x + 0.01 * math.cos(th), y + 0.01 * math.sin(th), th)
                for x, y, th in poses]
    a = np.array([blurred.process(i) for i in imgs], float)
    b = np.array([sharp.process(i) for i in imgs], float)
    c = np.array([sharp.process(i) for i in step], float)
    return a, b, float(np.abs(c - b).mean()), ms


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world-seed", type=int, default=0)
    ap.add_argument("--route", default="paper")
    ap.add_argument("--every", type=int, default=2, help="use every n-th training-path pose")
    ap.add_argument("--world", default=DEFAULT_WORLD)
    ap.add_argument("--texel-size", type=float, default=None, help="textured worlds only")
    ap.add_argument("--texture-contrast", type=float, default=None, help="textured worlds only")
    ap.add_argument("--smoke", action="store_true", help="2 pipelines, 5 poses")
    a = ap.parse_args(argv)
    options = {"texel_size": a.texel_size, "texture_contrast": a.texture_contrast}
    if a.every < 1:
        ap.error(f"--every={a.every} is invalid: must be >= 1")
    pipelines = PIPELINES[:2] if a.smoke else PIPELINES
    try:
        with Simulation(a.world_seed, world=a.world, world_options=options) as sim:
            poses = train(sim, get_route(a.route), Vision()).path[:: a.every, 1:4]
    except ValueError as err:
        ap.error(str(err))
    if a.smoke:
        poses = poses[:5]
    out = {p: _views(*p, poses, a.world_seed, a.world, options) for p in pipelines}
    ref_a, ref_b, _, _ = out[pipelines[0]]
    rows = []
    for (size, interp), (va, vb, flicker, ms) in out.items():
        corr = np.mean([np.corrcoef(x.ravel(), y.ravel())[0, 1]
                        for x, y in zip(vb, ref_b, strict=True)])
        rows.append({"render_size": size, "interpolation": interp, "render_ms": ms,
                     "diff_blurred": float(np.abs(va - ref_a).mean()),
                     "diff_unblurred": float(np.abs(vb - ref_b).mean()),
                     "corr_unblurred": float(corr), "flicker_1cm": flicker})
    print(f"{len(poses)} poses along route={a.route}, world={a.world} {options}, seed "
          f"{a.world_seed}; differences in "
          f"grey levels against {pipelines[0][0]}^2 / {pipelines[0][1]}")
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return rows


if __name__ == "__main__":
    main()
