"""Six random routes (route=random, route.seed 0-5) in each world, drawn on the world's map, and
the time each took to generate: docs/figures/random_routes.png (docs/routes.md).

    python docs/figures/random_routes.py [--world-seed 0] [--seeds 6] [--out docs/figures]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from mbnav.analysis.worldmap import draw_world  # noqa: E402
from mbnav.nav.pursuit import replay  # noqa: E402
from mbnav.nav.routes import random_route  # noqa: E402
from mbnav.sim import make_world  # noqa: E402

WORLDS = ("apartment_textured", "tussocks")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world-seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--out", default=str(Path(__file__).parent))
    a = ap.parse_args(argv)
    fig, axes = plt.subplots(1, len(WORLDS), figsize=(6.5 * len(WORLDS), 6.5))
    for ax, name in zip(axes, WORLDS, strict=True):
        world = make_world(name, a.world_seed)
        draw_world(ax, world.to_dict())
        for seed in range(a.seeds):
            t0 = time.perf_counter()
            route = random_route(world, seed)
            took = time.perf_counter() - t0
            poses = replay(route.start, route.commands)
            line, = ax.plot(poses[:, 0], poses[:, 1], lw=1.8,
                            label=f"seed {seed}: {route.length():.1f} m")
            ax.plot(*route.start[:2], marker="o", color=line.get_color(), ms=6)
            print(f"{name} world.seed={a.world_seed} route.seed={seed}: "
                  f"{route.length():.2f} m, {took:.2f} s")
        ax.set_title(f"world={name}, world.seed={a.world_seed}: route=random, "
                     f"route.seed 0-{a.seeds - 1}")
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    out = Path(a.out) / "random_routes.png"
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
