"""Figures of the fitness check, per world seed × route: views along the route, rotational
familiarity, trial trajectories on the map, and on-route steering. Matplotlib is imported inside
the functions (Figure objects, no pyplot state); each PNG is written atomically."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd

from mbnav.io import atomic_write_bytes


def plot_views(res: dict):
    """Image strip: camera renders (top) and processed 33×33 views (bottom) along the route."""
    from matplotlib.figure import Figure

    n = len(res["rgb"])
    fig = Figure(figsize=(1.6 * n, 3.6))
    axes = fig.subplots(2, n, squeeze=False)
    for k in range(n):
        x, y, th = res["view_poses"][k]
        axes[0, k].imshow(res["rgb"][k])
        axes[0, k].set_title(f"({x:.1f}, {y:.1f}) {np.degrees(th):.0f}°", fontsize=7)
        axes[1, k].imshow(res["grey"][k], cmap="gray", vmin=0, vmax=255)
        for c in (4.5, 10.5, 21.5, 26.5):  # field edges: left 0-21, middle 5-26, right 11-32
            axes[1, k].axvline(c, color="tab:red", lw=0.4, alpha=0.6)
        for a in axes[:, k]:
            a.set_xticks([])
            a.set_yticks([])
    job = res["job"]
    fig.suptitle(f"views along route {job['label']}, world seed {job['world_seed']}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_trajectories(res: dict):
    """Top-down map per controller: training path (black) and trial paths (green: success)."""
    from matplotlib.figure import Figure

    from mbnav.analysis import draw_world

    job = res["job"]
    df = pd.DataFrame(res["trials"])
    ctrls = job["controllers"]
    fig = Figure(figsize=(3.0 * len(ctrls), 3.8))
    axes = fig.subplots(1, len(ctrls), squeeze=False)[0]
    world = {**res["world"], "start": res["path"][0, 1:3].tolist(),
             "end": res["path"][-1, 1:3].tolist()}
    for ax, ctrl in zip(axes, ctrls, strict=True):
        draw_world(ax, world, success_radius=job["success_radius"])
        ax.plot(res["path"][:, 1], res["path"][:, 2], color="k", lw=1.5)
        ok = df[df.controller == ctrl].success.tolist()
        for xy, good in zip(res["paths"][ctrl], ok, strict=True):
            ax.plot(xy[:, 0], xy[:, 1], color="tab:green" if good else "tab:red", lw=0.8)
        ax.set_title(f"{ctrl}: {sum(ok)}/{len(ok)}", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("")
        ax.set_ylabel("")
    fig.suptitle(f"trials, route {job['label']}, world seed {job['world_seed']}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_familiarity(res: dict):
    """Rotational familiarity per pose (columns): novelty / max (top) and steering signal
    (d_L − d_R)/(d_L + d_R) (bottom) vs heading offset, one line per model."""
    from matplotlib.figure import Figure

    fam = res["familiarity"]
    n = len(fam["poses"])
    fig = Figure(figsize=(3.2 * n, 5.2))
    axes = fig.subplots(2, n, squeeze=False, sharex=True)
    off = fam["offsets_deg"]
    for k in range(n):
        for name, curves in fam["curves"].items():
            c = curves[k]
            axes[0, k].plot(off, c / max(float(np.max(c)), 1e-12), label=name, lw=1)
            axes[1, k].plot(off, fam["signals"][name][k], label=name, lw=1)
        x, y, th = fam["poses"][k]
        axes[0, k].set_title(f"pose ({x:.1f}, {y:.1f}, {np.degrees(th):.0f}°)", fontsize=8)
        axes[1, k].set_xlabel("heading offset (deg)")
        for a in axes[:, k]:
            a.axvline(0, color="k", lw=0.5)
        axes[1, k].axhline(0, color="k", lw=0.5)
    axes[0, 0].set_ylabel("middle novelty / max")
    axes[1, 0].set_ylabel("signal (restoring: sign = offset)")
    axes[0, -1].legend(fontsize=6)
    job = res["job"]
    fig.suptitle(f"rotational familiarity, route {job['label']}, world seed {job['world_seed']}",
                 fontsize=9)
    fig.tight_layout()
    return fig


def plot_steering(res: dict):
    """On-route steering: ω the law commands on the training path vs the ω the route needs."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3.2))
    ax = fig.subplots()
    steer = res["familiarity"]["steering"]
    for k, (name, st) in enumerate(steer.items()):
        if k == 0:
            ax.plot(st["t"], st["needed"], color="k", lw=2, label="needed (training ω × v ratio)")
        ax.plot(st["t"], st["predicted"], lw=1, label=f"{name}: −α·s at offset 0")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set(xlabel="training time (s)", ylabel="ω (rad/s)")
    ax.legend(fontsize=6)
    job = res["job"]
    ax.set_title(f"on-route steering, route {job['label']}, world seed {job['world_seed']}",
                 fontsize=9)
    fig.tight_layout()
    return fig


def save_figures(results: list[dict], out: Path) -> list[Path]:
    paths = []
    for res in results:
        tag = f"s{res['job']['world_seed']}_{res['job']['label']}"
        for kind, fn in (("views", plot_views), ("familiarity", plot_familiarity),
                         ("trajectories", plot_trajectories), ("steering", plot_steering)):
            if kind in ("familiarity", "steering") and not len(res["familiarity"]["poses"]):
                continue
            path = out / f"{kind}_{tag}.png"
            buf = io.BytesIO()
            fn(res).savefig(buf, dpi=110, format="png")
            atomic_write_bytes(path, buf.getvalue())
            paths.append(path)
    return paths
