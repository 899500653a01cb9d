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

from mbnav.config import check_int, invalid
from mbnav.io import atomic_write_bytes
from mbnav.run_folder import RunFolder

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


READOUT_NAMES = {"StoredMemory": "stored memory", "MBON": "MBON", "BilateralMBON": "bilateral MBON",
                 "OpponentMBON": "opponent MBON", "ScanningMBON": "scanning MBON"}
ENCODER_NAMES = {"PerfectMemory": "perfect memory"}
SUCCESS, FAILURE = "tab:green", "tab:orange"


def _values(df: pd.DataFrame, col: str) -> list:
    return sorted({v for v in df[col].dropna()}, key=str) if col in df.columns else []


def model_label(row: pd.Series | dict) -> str:
    """"FlyHash κ = 0.1, stored memory", "LSH, MBON", "perfect memory" for one trial row."""
    enc = str(row.get("encoder") or row.get("model") or "model")
    name = ENCODER_NAMES.get(enc, enc)
    k = row.get("encoder.kappa")
    if enc == "FlyHash" and k is not None and not pd.isna(k):
        name += f" κ = {float(k):g}"
    ro = row.get("readout")
    if ro is not None and not pd.isna(ro) and enc != "PerfectMemory":
        label = READOUT_NAMES.get(str(ro), str(ro))
        if str(row.get("steering._target_", "")).endswith(".ScanSteering"):     # steering=scan
            label = f"scanning {label}"
        name += ", " + label
    return name


def run_title(df: pd.DataFrame) -> str:
    """What ``df`` shows, for a figure title: its models (perfect memory only when it is the sole
    model) — its worlds, its routes, e.g. "FlyHash κ = 0.1, stored memory — apartment_textured,
    route paper"."""
    if df.empty:
        raise invalid("df", "(0 rows)", "must hold at least one trial", as_typed=True)
    rows = df[df["model"] != "PerfectMemory"] if "model" in df.columns else df
    rows = rows if len(rows) else df
    cols = [c for c in ("encoder", "encoder.kappa", "readout", "model") if c in rows.columns]
    labels = list(dict.fromkeys(model_label(r) for _, r in
                                rows[cols].drop_duplicates().iterrows()))
    models = "; ".join(labels) if len(labels) <= 3 else f"{len(labels)} models"
    where = where_label(df)
    return models + (" — " + where if where else "")


def where_label(df: pd.DataFrame) -> str:
    """The worlds and routes of ``df``'s trials, e.g. "apartment_textured, route paper" ("" if
    the table records neither)."""
    where = [", ".join(map(str, _values(df, "world.name")))]
    routes = _values(df, "route.name")
    if routes:
        where.append("route " + ", ".join(map(str, routes)))
    return ", ".join(w for w in where if w)


def _map_aspect(df: pd.DataFrame, frame: str) -> float:
    """Height / width of the world map in ``frame`` (0.8 if the world has no bounds)."""
    from .worldmap import frame_rect, world_bounds

    try:
        x0, x1, y0, y1 = frame_rect(*world_bounds(load_world(df[RUN_COLUMN].iloc[0])), frame)
    except (ValueError, KeyError):
        return 0.8
    return (y1 - y0 + 0.4) / (x1 - x0 + 0.4)


def map_legend_handles(success_radius: float | None, outcomes: bool = True) -> list:
    """Proxy artists for the map legend: start, route end, training path, success radius and
    (``outcomes``) successful and failed trials."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], marker="^", color="green", ms=8, ls="none", label="start"),
               Line2D([], [], marker="*", color="red", ms=11, ls="none", label="route end"),
               Line2D([], [], color="black", lw=2.0, label="training route")]
    if success_radius:
        handles.append(Line2D([], [], color="red", ls="--", lw=1.0,
                              label=f"success radius ({success_radius:g} m)"))
    if outcomes:
        handles += [Line2D([], [], color=SUCCESS, lw=1.5, label="trial: success"),
                    Line2D([], [], color=FAILURE, lw=1.5, label="trial: failure")]
    return handles


def plot_trajectories(df: pd.DataFrame, by: str | None = None, n_per_group: int = 10,
                      ncols: int = 4, success_radius: float | None = None,
                      frame: str = "world", title: str | None = None) -> Figure:
    """Fig. 3A: up to ``n_per_group`` trajectories per value of column ``by``, one panel each.

    Each panel: world map, training path (black line, ``gid="training"``), trial paths
    (``gid="trial"``, green if successful, orange otherwise). Panel titles name the group; the
    figure's title names the model and world (:func:`run_title`, or ``title``), and one legend
    below the panels names the markers, lines and the success circle.
    ``success_radius`` (m; default: the one recorded with the trials) draws the success circle.
    ``frame``: "world" (x, y) or "paper" (y, −x), as the paper's figures.
    """
    success_radius = success_radius_of(df) if success_radius is None else success_radius
    n_per_group = check_int("n_per_group", n_per_group, 1)
    groups = _groups(df, by)
    ncols = max(1, min(ncols, len(groups)))
    nrows = int(np.ceil(len(groups) / ncols))
    width = 3.3
    legend_cols = max(1, min(6, int(width * ncols / 1.45)))   # about 1.45 in per entry
    legend_h = 0.3 * int(np.ceil(6 / legend_cols))
    fig = Figure(figsize=(width * ncols,
                          ((width - 0.5) * _map_aspect(df, frame) + 0.7) * nrows + 0.4 + legend_h),
                 layout="constrained")
    fig.get_layout_engine().set(w_pad=0.02, h_pad=0.02, wspace=0.02, hspace=0.02)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[len(groups):]:
        ax.remove()
    for ax, (label, g) in zip(axes.flat, groups, strict=False):
        first = g[RUN_COLUMN].iloc[0]
        draw_world(ax, load_world(first), success_radius=success_radius, frame=frame)
        tr = _training_xy(first, frame)
        if tr is not None:
            ax.plot(*tr, color="black", lw=2.0, gid="training", label="training", zorder=4)
        shown = g.head(n_per_group)
        for _, row in shown.iterrows():
            a = trial_arrays(row[RUN_COLUMN], row[TRIAL_COLUMN])
            ok = bool(row.get("success", False))
            ax.plot(*to_frame(a["x"], a["y"], frame), lw=1.0, alpha=0.8, gid="trial",
                    color=SUCCESS if ok else FAILURE, zorder=3)
        n_ok = int(shown["success"].astype(bool).sum()) if "success" in shown else 0
        ax.set_title(f"{label} ({len(shown)} trials, {n_ok} successful)", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.label.set_fontsize(8)
    fig.suptitle(run_title(df) if title is None else title, fontsize=11)
    fig.legend(handles=map_legend_handles(success_radius), loc="outside lower center",
               ncols=legend_cols, fontsize=8, frameon=False)
    return fig


def plot_final_positions(df: pd.DataFrame, by: str | None = None,
                         success_radius: float | None = None, frame: str = "world",
                         title: str | None = None) -> Figure:
    """Fig. 3B: final (x, y) of every trial over the map, one colour per value of ``by``.

    Final positions come from the last sample of each trial's arrays (or the ``final_x`` /
    ``final_y`` columns when present). One scatter collection per group, labelled by group;
    without ``by``, one for the successful trials (green) and one for the failed (orange).
    The legend sits outside the map, to its right; the title names the model and world
    (:func:`run_title`, or ``title``). ``frame``: "world" or "paper", as in
    :func:`plot_trajectories`.
    """
    success_radius = success_radius_of(df) if success_radius is None else success_radius
    fig = Figure(figsize=(8.2, 5.8), layout="constrained")
    ax = fig.subplots()
    first = df[RUN_COLUMN].iloc[0]
    world = load_world(first)
    draw_world(ax, world, success_radius=success_radius, frame=frame)
    tr = _training_xy(first, frame)
    if tr is not None:
        ax.plot(*tr, color="black", lw=2.0, gid="training", label="training", zorder=4)
    colours = matplotlib.colormaps["viridis"]
    if by is None and "success" in df.columns:
        ok = df["success"].astype(bool)
        groups = [(lab, g) for lab, g in (("trial: success", df[ok]), ("trial: failure", df[~ok]))
                  if len(g)]
        colour = {"trial: success": SUCCESS, "trial: failure": FAILURE}
    else:
        groups = _groups(df, by)
        colour = {lab: colours(i / max(1, len(groups) - 1)) if len(groups) > 1 else "tab:blue"
                  for i, (lab, _) in enumerate(groups)}
    for label, g in groups:
        xy = np.array([to_frame(*final_xy(r), frame) for _, r in g.iterrows()])
        ax.scatter(xy[:, 0], xy[:, 1], s=18, alpha=0.8, label=label, zorder=6,
                   color=colour[label], edgecolors="k", linewidths=0.3)
    handles = map_legend_handles(success_radius, outcomes=False)
    handles[2].set_label("training")
    if success_radius:      # a trial succeeds where it ends inside the circle
        handles[3].set_label(f"success radius ({success_radius:g} m):\na trial ending inside "
                             "succeeds")
    ax.legend(handles=[*handles, *ax.collections], fontsize=7, loc="upper left",
              bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)
    name = run_title(df) if title is None else title
    ax.set_title(f"{name}\nfinal positions of {len(df)} trials", fontsize=10)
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
    for path, fig in zip(RunFolder(run).figures, (       # trajectories.png, final_positions.png
            plot_trajectories(df, by=None, n_per_group=len(df), success_radius=radius,
                              frame=frame),
            plot_final_positions(df, success_radius=radius, frame=frame)), strict=True):
        save_figure(fig, path, dpi=120)
        out.append(path)
    return out


def save_figure(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically (:func:`mbnav.io.atomic_write_bytes`)."""
    import io as _io

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    atomic_write_bytes(Path(path), buf.getvalue())
    return Path(path)


__all__ = ["plot_trajectories", "plot_final_positions", "save_run_figures", "final_xy",
           "route_endpoints", "success_radius_of", "run_title", "model_label", "where_label",
           "save_figure"]
