"""Trajectory and final-position plots over the world map (the paper's Fig. 3A and 3B).

Each trajectory is the (x, y) path from ``trials/NNNNNN.npz``; the training path (black) comes
from ``training.npz``. Groups (e.g. N_KC) get one panel each in Fig. 3A and one colour in 3B.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .load import (
    RUN_COLUMN,
    TRIAL_COLUMN,
    load_results,
    load_training,
    load_world,
    trial_arrays,
)
from .worldmap import draw_world, route_endpoints, to_frame


def _training_xy(run_dir: str, frame: str = "world") -> tuple[np.ndarray, np.ndarray] | None:
    try:
        tr = load_training(run_dir)
    except ValueError:
        return None
    return to_frame(tr["x"], tr["y"], frame) if "x" in tr else None


SHORT_NAMES = {"encoder.n_kc": "N_KC", "encoder.kappa": "κ"}


def _group_label(key: object, by: str | None) -> str:
    """Panel/legend text for group ``key`` of column ``by``: "N_KC = 300", "no KC (perfect
    memory)" for a missing N_KC (the paper's "No KC"), "all trials" without grouping."""
    if by is None:
        return "all trials"
    if key is None or (isinstance(key, float) and np.isnan(key)):
        return "no KC (perfect memory)" if by == "encoder.n_kc" else f"{by}: none"
    if isinstance(key, float) and key.is_integer():
        key = int(key)
    return f"{SHORT_NAMES.get(by, by)} = {key}"


def _groups(df: pd.DataFrame, by: str | None) -> list[tuple[str, pd.DataFrame]]:
    if by is None or by not in df.columns:
        return [(_group_label(None, None), df)]
    return [(_group_label(k, by), g) for k, g in df.groupby(by, dropna=False, sort=True)]


def plot_trajectories(df: pd.DataFrame, by: str | None = None, n_per_group: int = 10,
                      ncols: int = 4, success_radius: float | None = None,
                      frame: str = "world") -> Figure:
    """Fig. 3A: up to ``n_per_group`` trajectories per value of column ``by``, one panel each.

    Each panel: world map, training path (black line, ``gid="training"``), trial paths
    (``gid="trial"``, green if successful, orange otherwise). Panel titles name the group.
    ``success_radius`` (m; default: the one recorded with the trials) draws the success circle.
    ``frame``: "world" (x, y) or "paper" (y, −x), as the paper's figures.
    """
    success_radius = success_radius_of(df) if success_radius is None else success_radius
    if n_per_group < 1:
        raise ValueError(f"n_per_group={n_per_group} is invalid: must be >= 1")
    groups = _groups(df, by)
    ncols = max(1, min(ncols, len(groups)))
    nrows = int(np.ceil(len(groups) / ncols))
    fig = Figure(figsize=(3.6 * ncols, 4.2 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[len(groups):]:
        ax.remove()
    for ax, (label, g) in zip(axes.flat, groups, strict=False):
        first = g[RUN_COLUMN].iloc[0]
        draw_world(ax, load_world(first), success_radius=success_radius, frame=frame)
        tr = _training_xy(first, frame)
        if tr is not None:
            ax.plot(*tr, color="black", lw=2.0, gid="training", label="training", zorder=4)
        for _, row in g.head(n_per_group).iterrows():
            a = trial_arrays(row[RUN_COLUMN], row[TRIAL_COLUMN])
            ok = bool(row.get("success", False))
            ax.plot(*to_frame(a["x"], a["y"], frame), lw=1.0, alpha=0.8, gid="trial",
                    color="tab:green" if ok else "tab:orange", zorder=3)
        ax.set_title(f"{label} ({min(len(g), n_per_group)} trials)", fontsize=9)
    fig.tight_layout()
    return fig


def plot_final_positions(df: pd.DataFrame, by: str | None = None,
                         success_radius: float | None = None, frame: str = "world") -> Figure:
    """Fig. 3B: final (x, y) of every trial over the map, one colour per value of ``by``.

    Final positions come from the last sample of each trial's arrays (or the ``final_x`` /
    ``final_y`` columns when present). One scatter collection per group, labelled by group.
    ``frame``: "world" or "paper", as in :func:`plot_trajectories`.
    """
    success_radius = success_radius_of(df) if success_radius is None else success_radius
    fig = Figure(figsize=(5.5, 6.0))
    ax = fig.subplots()
    first = df[RUN_COLUMN].iloc[0]
    world = load_world(first)
    draw_world(ax, world, success_radius=success_radius, frame=frame)
    tr = _training_xy(first, frame)
    if tr is not None:
        ax.plot(*tr, color="black", lw=2.0, gid="training", label="training", zorder=4)
    colours = matplotlib.colormaps["viridis"]
    groups = _groups(df, by)
    for i, (label, g) in enumerate(groups):
        xy = np.array([to_frame(*final_xy(r), frame) for _, r in g.iterrows()])
        ax.scatter(xy[:, 0], xy[:, 1], s=18, alpha=0.8, label=label, zorder=6,
                   color=colours(i / max(1, len(groups) - 1)) if len(groups) > 1 else "tab:blue",
                   edgecolors="k", linewidths=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"final positions of {len(df)} trials")
    fig.tight_layout()
    return fig


def final_xy(row: pd.Series) -> tuple[float, float]:
    """Final (x, y) of one trial row: ``final_x``/``final_y`` columns, else the trial's arrays."""
    if "final_x" in row and "final_y" in row and not pd.isna(row["final_x"]):
        return float(row["final_x"]), float(row["final_y"])
    a = trial_arrays(row[RUN_COLUMN], row[TRIAL_COLUMN])
    return float(a["x"][-1]), float(a["y"][-1])


def success_radius_of(df: pd.DataFrame, default: float = 2.0) -> float:
    """The success radius recorded with the trials (``trial.success_radius``), else ``default``."""
    for col in ("trial.success_radius", "success_radius"):
        if col in df.columns and df[col].notna().any():
            return float(df[col].dropna().iloc[0])
    return default


def save_run_figures(run_dir: str | Path, frame: str = "world") -> list[Path]:
    """Write ``trajectories.png`` and ``final_positions.png`` into ``run_dir`` (in ``frame``);
    return the paths."""
    run = Path(run_dir)
    df = load_results(run)
    radius = success_radius_of(df)
    out = []
    for name, fig in (
        ("trajectories.png", plot_trajectories(df, by=None, n_per_group=len(df),
                                               success_radius=radius, frame=frame)),
        ("final_positions.png", plot_final_positions(df, success_radius=radius, frame=frame)),
    ):
        fig.savefig(run / name, dpi=120, bbox_inches="tight")
        out.append(run / name)
    return out


__all__ = ["plot_trajectories", "plot_final_positions", "save_run_figures", "final_xy",
           "route_endpoints", "success_radius_of"]
