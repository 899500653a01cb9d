"""Step time of world=tussocks against the textured apartment, and the outdoor world's figures.

    python benchmarks/bench_tussocks.py [--repeats 5] [--figures docs/figures] [--smoke]

Per world, along its route's training path (apartment_textured: the paper route; tussocks:
tussock_east, planned on world seed 0), each row times 48² TinyRenderer renders at the path's
poses, control periods of physics (12 substeps, the robot driving the route's commands) and the
vision pipeline (33², blur, fields) on those renders, in this thread's CPU time
(``time.thread_time``: a shared machine's waits for a core are left out). A step is the sum
(the model's novelty is the same in every world and is left out). Rows are interleaved over
``repeats`` runs; the table gives the median over runs, in ms per step.

``--smoke``: one run of 20 poses and 20 control periods per world (checks that it runs).
``--figures DIR`` also writes ``tussocks_map.png`` (top-down map of world seed 0 with both
trails' planned paths) and ``tussocks_views.png`` (renders at eight headings at three poses of
each trail, and the 33² grey views of the first row).
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numpy as np

from mbnav.nav import Vision
from mbnav.nav.pursuit import replay
from mbnav.nav.routes import resolve_route
from mbnav.sim import Simulation, make_world
from mbnav.sim.tussocks import TRAILS

CASES = (("apartment_textured", "paper"), ("tussocks", "tussock_east"))


def _route(world: str, name: str):
    """The named route (scripted, or planned on the world's seed 0) from the route registry."""
    return resolve_route(name, make_world(world, 0))


def time_world(world: str, route, vision: Vision, limit: int | None = None) -> dict[str, float]:
    """ms per control period: render, physics, vision and their sum along ``route`` (its first
    ``limit`` poses and control periods, if set)."""
    with Simulation(0, world=world) as sim:
        poses = replay(route.start, route.commands, step=0.05)[:limit]
        sim.render_at(*poses[0])
        t = time.thread_time()
        imgs = [sim.render_at(*q) for q in poses]
        render = (time.thread_time() - t) / len(poses)
        t = time.thread_time()
        for img in imgs:
            vision.fields(img)
        vis = (time.thread_time() - t) / len(imgs)
        sim.reset(*route.start)
        n, t = 0, time.thread_time()
        for v, w, dur in route.commands:
            for _ in range(int(round(dur / sim.control_dt))):
                if limit is not None and n >= limit:
                    break
                sim.step(v, w)
                n += 1
        physics = (time.thread_time() - t) / n
    ms = {"render": render, "physics": physics, "vision": vis}
    ms = {k: 1000 * v for k, v in ms.items()}
    ms["step"] = sum(ms.values())
    return ms


def figures(folder: Path) -> None:
    import cv2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mbnav.analysis.worldmap import draw_world

    folder.mkdir(parents=True, exist_ok=True)
    world = make_world("tussocks", 0)
    routes = {t: resolve_route(t, world) for t in TRAILS}
    fig, ax = plt.subplots(figsize=(7, 7))
    draw_world(ax, world.to_dict())
    for b in world.decor:
        ax.plot([b.xmin, b.xmax], [b.ymin, b.ymax], color="0.2", lw=3)
    for (name, r), c in zip(routes.items(), ("tab:blue", "tab:orange"), strict=True):
        path = replay(r.start, r.commands)
        ax.plot(path[:, 0], path[:, 1], color=c, lw=2, label=name)
        ax.plot(*path[0, :2], "^", color=c, ms=9)
        ax.plot(*path[-1, :2], "*", color=c, ms=12)
    lim = max(abs(b.xmax) for b in world.decor) + 0.5
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.legend(loc="lower right")
    ax.set_title("world=tussocks, world.seed=0: clutter, trails, skyline panels")
    fig.tight_layout()
    fig.savefig(folder / "tussocks_map.png", dpi=110)
    plt.close(fig)
    vision = Vision()
    rows, grey = [], []
    with Simulation(0, world="tussocks") as sim:
        for r in routes.values():
            path = replay(r.start, r.commands)
            for k in (0, len(path) // 2, len(path) - 1):
                x, y, th = path[k]
                imgs = [sim.render_at(x, y, th + j * math.pi / 4) for j in range(8)]
                rows.append(np.concatenate([cv2.resize(i, (144, 144),
                                                       interpolation=cv2.INTER_NEAREST)
                                            for i in imgs], axis=1))
                if not grey:
                    grey = [vision.process(i) for i in imgs]
    img = np.concatenate(rows, axis=0)
    cv2.imwrite(str(folder / "tussocks_views.png"), img[:, :, ::-1])
    g = np.concatenate([cv2.resize(np.clip(v, 0, 255).astype(np.uint8), (144, 144),
                                   interpolation=cv2.INTER_NEAREST) for v in grey], axis=1)
    cv2.imwrite(str(folder / "tussocks_views33.png"), g)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--figures", type=Path, default=None)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes: checks that it runs")
    args = ap.parse_args()
    limit = 20 if args.smoke else None
    if args.smoke:
        args.repeats = 1
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import cv2

    cv2.setNumThreads(1)
    vision = Vision()
    routes = {w: _route(w, r) for w, r in CASES}
    runs = {w: [] for w, _ in CASES}
    for _ in range(args.repeats):
        for w, _r in CASES:
            runs[w].append(time_world(w, routes[w], vision, limit))
    print("| world | route | render | physics | vision | step (ms) |")
    print("|---|---|---|---|---|---|")
    med = {}
    for w, r in CASES:
        med[w] = {k: float(np.median([x[k] for x in runs[w]])) for k in runs[w][0]}
        m = med[w]
        print(f"| {w} | {r} | {m['render']:.2f} | {m['physics']:.2f} | {m['vision']:.2f} | "
              f"{m['step']:.2f} |")
    ratio = med["tussocks"]["step"] / med["apartment_textured"]["step"]
    print(f"tussocks / apartment_textured step: {ratio:.2f}x")
    if args.figures is not None:
        figures(args.figures)


if __name__ == "__main__":
    main()
