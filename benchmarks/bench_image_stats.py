"""Measured image statistics of the route views of worlds, against natural photographs.

    python benchmarks/bench_image_stats.py [--worlds apartment,apartment_textured] [--seeds 0,1]
                                           [--route paper] [--figures DIR]
    python benchmarks/bench_image_stats.py --worlds apartment_textured --texture-contrasts 0,1,2
    python benchmarks/bench_image_stats.py --smoke        # tiny: 3 views, 3 turns, 3 moves

For each world and world seed: the route's training views (mbnav.nav.train, 25 views for
``paper``) measured by mbnav.measure.views.world_stats: amplitude-spectrum slope (mean ± sd over the
views) through the robot's pipeline (33x33 grey, 7x7 blur) and without the blur (33x33 grey),
RMS contrast (std/mean), the RIDF half-width (turn at which the mean RIDF first reaches half its
value at 90 degrees) and the TIDF at 0.1 m and 0.5 m (mean over poses and both directions along
the heading, grey levels RMS). The last rows: scikit-image's photographs through the same
pipeline (each whole photo treated as a 48x48 render): the reference set of scenes and objects
(mbnav.measure.photos.SCENES), and apart from it the surface textures (grass, gravel, brick).
``--figures DIR`` writes spectra.png, ridf.png, tidf.png and a montage of each world's route
views (views_<world>_seed<k>.png).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mbnav import DEFAULT_WORLD
from mbnav.analysis import imagestats as S
from mbnav.config import fail, fence
from mbnav.measure import photos as P
from mbnav.measure import views as V
from mbnav.nav import Vision

TEXTURED = ("apartment_textured",)  # worlds that take world.texture_contrast
SMOKE = {"angles_deg": (0, 10, 90), "offsets_m": (0.0, 0.1, 0.5), "n_views": 3}


def _pm(mean: float, sd: float) -> str:
    return f"{mean:.2f} ± {sd:.2f}"


def _num(x: float, fmt: str = ".1f") -> str:
    return "—" if not math.isfinite(x) else format(x, fmt)


def table(rows: list[dict], refs: list[dict]) -> str:
    """The markdown table of the world rows and the reference-photo row."""
    head = ("| world | seed | views | slope | slope, unblurred | RMS contrast | RIDF half-width "
            "(deg) | TIDF 0.1 m | TIDF 0.5 m |")
    lines = [head, "|" + "---|" * head.count(" | ") + "---|"]
    for r in rows:
        lines.append(f"| {r['world']} | {r['world_seed']} | {r['n_views']} | "
                     f"{_pm(r['slope_mean'], r['slope_sd'])} | "
                     f"{_pm(r['slope_mean_unblurred'], r['slope_sd_unblurred'])} | "
                     f"{_pm(r['contrast_mean'], r['contrast_sd'])} | "
                     f"{_num(r['ridf_half_width_deg'])} | {_num(r['tidf_0.1'])} | "
                     f"{_num(r['tidf_0.5'])} |")
    for ref in refs:
        lines.append(f"| {ref['label']} ({len(ref['names'])}) | — | {ref['n_views']} | "
                     f"{_pm(ref['slope_mean'], ref['slope_sd'])} | "
                     f"{_pm(ref['slope_mean_unblurred'], ref['slope_sd_unblurred'])} | "
                     f"{_pm(ref['contrast_mean'], ref['contrast_sd'])} | — | — | — |")
    return "\n".join(lines)


def reference(vision: Vision, names=P.SCENES, tiles: int = 1,
              label: str = "reference photos") -> dict:
    """View statistics of the reference photos, with and without the blur."""
    views = P.reference_photos(vision, names=names, tiles=tiles)
    sharp = P.reference_photos(V.unblurred(vision), names=names, tiles=tiles)
    allv, alls = np.concatenate(list(views.values())), np.concatenate(list(sharp.values()))
    out = {"label": label, "names": sorted(views), "views": allv, **S.view_stats(allv),
           **{f"{k}_unblurred": v for k, v in S.view_stats(alls).items() if k.startswith("slope")}}
    return {**out, **S.mean_spectrum(allv),
            "spectrum_mean_unblurred": S.mean_spectrum(alls)["spectrum_mean"]}


def _label(r: dict) -> str:
    return r["label"] if "world" not in r else f"{r['world']} seed {r['world_seed']}"


def figures(rows: list[dict], ref: dict, folder: Path) -> list[Path]:
    """spectra.png, ridf.png, tidf.png and views_<world>_seed<k>.png in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    fig = Figure(figsize=(5, 4), layout="constrained")
    ax = fig.add_subplot()
    for i, r in enumerate([*rows, ref]):
        f, a, b = r["spectrum_freqs"], r["spectrum_mean"], r["spectrum_mean_unblurred"]
        ax.loglog(f, a / a[0], marker=".", color=f"C{i}",
                  label=f"{_label(r)}: slope {r['slope_mean']:.2f}")
        ax.loglog(f, b / b[0], "--", color=f"C{i}",
                  label=f"unblurred: slope {r['slope_mean_unblurred']:.2f}")
    ax.loglog(f, 1 / f, "k:", label="1/f")
    ax.set(xlabel="spatial frequency (cycles/image)", ylabel="mean amplitude (÷ value at 1)",
           title="33x33 views: solid with the 7x7 blur, dashed without")
    ax.legend(fontsize=7)
    out.append(folder / "spectra.png")
    fig.savefig(out[-1], dpi=120)
    for key, x, xlabel in (("ridf", "angles_deg", "turn (deg, CCW +)"),
                           ("tidf", "offsets_m", "move along the heading (m, forward +)")):
        fig = Figure(figsize=(5, 3.5), layout="constrained")
        ax = fig.add_subplot()
        for r in rows:
            ax.plot(r[x], r[f"{key}_mean"], label=_label(r))
        ax.set(xlabel=xlabel, ylabel="RMS difference (grey levels)",
               title=f"mean {key.upper()} over the route views")
        ax.legend(fontsize=7)
        out.append(folder / f"{key}.png")
        fig.savefig(out[-1], dpi=120)
    for r in rows:
        views = r["views"]
        k = math.ceil(math.sqrt(len(views)))
        fig = Figure(figsize=(1.2 * k, 1.2 * math.ceil(len(views) / k) + 0.3),
                     layout="constrained")
        for i, v in enumerate(views):
            ax = fig.add_subplot(math.ceil(len(views) / k), k, i + 1)
            ax.imshow(v, cmap="gray", vmin=0, vmax=255)
            ax.set_axis_off()
        fig.suptitle(f"{_label(r)}: the {len(views)} route views", fontsize=9)
        out.append(folder / f"views_{_slug(r)}.png")
        fig.savefig(out[-1], dpi=120)
        name = r["world"].split(" ")[0]
        out.append(folder / f"renders_{_slug(r)}.png")
        gallery(name, r["world_seed"], r["poses"], out[-1], options=r.get("world_options"))
    return out


def _slug(r: dict) -> str:
    """``<world>_seed<k>``, with ``_contrast<c>`` for a texture-contrast row."""
    c = (r.get("world_options") or {}).get("texture_contrast")
    tail = "" if c is None else f"_contrast{c:g}"
    return f"{r['world'].split(' ')[0]}{tail}_seed{r['world_seed']}"


def gallery(world: str, seed: int, poses, path: Path, size: int = 192,
            options: dict | None = None) -> None:
    """Four colour renders at ``size``² from poses spread along the route (what the world looks
    like before the robot's 33x33 pipeline)."""
    from mbnav.sim import Simulation

    picks = np.linspace(0, len(poses) - 1, 4).round().astype(int)
    with Simulation(seed, world=world, render_size=size, world_options=options) as sim:
        imgs = [sim.render_at(*poses[i]) for i in picks]
    fig = Figure(figsize=(8, 2.3), layout="constrained")
    for k, (i, img) in enumerate(zip(picks, imgs, strict=True)):
        ax = fig.add_subplot(1, 4, k + 1)
        ax.imshow(img)
        ax.set_title(f"view {i + 1}", fontsize=8)
        ax.set_axis_off()
    fig.suptitle(f"{world} seed {seed}: renders at {size}x{size} along the route", fontsize=9)
    fig.savefig(path, dpi=120)


def _parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default=f"{DEFAULT_WORLD},apartment",
                    help="comma list of world names (default: the default world and the flat one)")
    ap.add_argument("--seeds", default="0", help="comma list of world seeds")
    ap.add_argument("--route", default="paper")
    ap.add_argument("--figures", default=None, metavar="DIR", help="write PNG figures here")
    ap.add_argument("--texture-contrasts", default=None,
                    help="comma list of world.texture_contrast values for the textured worlds "
                         "(default: the world's own)")
    ap.add_argument("--smoke", action="store_true",
                    help="tiny sizes: 3 views, 3 turns, 3 moves, 2 photos")
    a = ap.parse_args(argv)
    from mbnav.experiment.build import check_route_name
    from mbnav.sim import make_world

    a.worlds = [w.strip() for w in a.worlds.split(",") if w.strip()]
    try:
        a.texture_contrasts = ([None] if a.texture_contrasts is None else
                               [fence("world.texture_contrast", float(c), "--texture-contrasts")
                                for c in a.texture_contrasts.split(",") if c.strip()])
    except ValueError as err:
        ap.error(str(err).splitlines()[0])
    try:
        seeds = [s.strip() for s in a.seeds.split(",") if s.strip()]
        if not all(s.isdigit() for s in seeds):
            raise fail("--seeds", a.seeds, "a comma list of integers >= 0", as_typed=True)
        a.seeds = [fence("world.seed", int(s), "--seeds") for s in seeds]
        for w in a.worlds:
            make_world(w, 0)
        if a.route == "random":          # a random route needs route.seed: not taken here
            raise fail("--route", a.route, "a named route")
        check_route_name(a.route, "--route")
    except ValueError as err:
        ap.error(str(err).splitlines()[0])
    if not a.worlds or not a.seeds:
        ap.error(f"--worlds={a.worlds} --seeds={a.seeds} is invalid: must name >= 1 of each")
    return a


def main(argv=None) -> list[dict]:
    a = _parse(argv)
    sizes = SMOKE if a.smoke else {}
    t0 = time.perf_counter()
    rows = []
    for w in a.worlds:
        for c in (a.texture_contrasts if w in TEXTURED else [None]):
            opts = None if c is None else {"texture_contrast": c}
            for s in a.seeds:
                r = V.world_stats(w, s, a.route, world_options=opts, **sizes)
                if c is not None and a.texture_contrasts != [None]:
                    r["world"] = f"{w} (texture_contrast {c:g})"
                    r["world_options"] = opts
                rows.append(r)
    refs = [reference(Vision(), names=("astronaut",) if a.smoke else P.SCENES),
            reference(Vision(), names=("grass",) if a.smoke else P.SURFACES,
                      label="surface textures")]
    print(f"route={a.route}; slopes of the 33x33 views' amplitude spectra, mean ± sd over the "
          f"views; TIDF in RMS grey levels ({time.perf_counter() - t0:.1f} s)")
    print(table(rows, refs))
    if a.figures:
        for p in figures(rows, refs[0], Path(a.figures)):
            print(f"wrote {p}")
    return rows


if __name__ == "__main__":
    main()
