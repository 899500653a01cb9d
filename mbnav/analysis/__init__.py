"""Analysis of result files written by ``mbnav.run`` (no torch, no PyBullet).

Figures are built as ``matplotlib.figure.Figure`` objects without pyplot, so they render with
the Agg canvas whatever backend is active, hold no global pyplot state, and display inline in
Jupyter as the value of a cell.

``wilson_interval``, ``save_run_figures`` and ``load_results`` are the helpers ``mbnav.run``
calls (docs/architecture.md); the rest are the plots and tables the notebooks and
``python -m mbnav.report`` use. :func:`pack_results` (``python -m mbnav.analysis.pack``) packs a
sweep into the small folder that ships in ``docs/results/``; every reader takes either.
:mod:`.imagestats` holds the numbers of given views (spectrum slope, contrast, RIDF half-width).
What renders views, builds models or times them (image statistics of a world, capacity probes,
Tables 1 and 2 with real codecs, model timings) is :mod:`mbnav.measure`; nothing in this package
imports torch, PyBullet or the layers that do (tests/app/test_analysis_imports.py).
"""

from . import imagestats, worldmap
from .capacity import plot_false_familiar, predicted_false_familiar
from .load import (
    find_run_dirs,
    is_packed,
    load_results,
    load_run,
    load_summary,
    load_training,
    load_world,
    pick_model,
    repo_root,
    results_path,
    route_views,
    select_model,
    trial_arrays,
)
from .performance import (
    add_item_bits,
    add_memory_bits,
    binary_entropy,
    label_infomax,
    memory_bits_frame,
    plot_success_vs,
    plot_success_vs_item_bits,
    plot_success_vs_memory,
    plot_success_vs_nkc,
    plot_success_vs_nkc_by_world,
)
from .readouts import plot_readouts, readout_table, variant_label
from .stats import mcnemar_exact, paired_success, success_table, wilson_interval
from .summary import config_table, paired_table, to_markdown
from .tables import operations_with_times, step_time_table
from .trajectories import final_xy, plot_final_positions, plot_trajectories, save_run_figures
from .worldmap import draw_world


def pack_results(sweep_dir, out_dir, n_trajectories=10, command=None, note="",
                 trajectory_dtype="float32"):
    """:func:`mbnav.analysis.pack.pack_results` (imported on call, so that
    ``python -m mbnav.analysis.pack`` runs its module once)."""
    from .pack import pack_results as pack

    return pack(sweep_dir, out_dir, n_trajectories=n_trajectories, command=command, note=note,
                trajectory_dtype=trajectory_dtype)


__all__ = [
    "imagestats",
    "worldmap",
    "operations_with_times",
    "step_time_table",
    "add_memory_bits",
    "label_infomax",
    "memory_bits_frame",
    "plot_false_familiar",
    "predicted_false_familiar",
    "route_views",
    "pick_model",
    "results_path",
    "add_item_bits",
    "binary_entropy",
    "config_table",
    "paired_table",
    "load_summary",
    "plot_success_vs",
    "plot_success_vs_item_bits",
    "plot_success_vs_memory",
    "plot_success_vs_nkc",
    "plot_success_vs_nkc_by_world",
    "select_model",
    "to_markdown",
    "draw_world",
    "final_xy",
    "find_run_dirs",
    "is_packed",
    "pack_results",
    "repo_root",
    "load_results",
    "load_run",
    "load_training",
    "load_world",
    "plot_final_positions",
    "plot_trajectories",
    "save_run_figures",
    "mcnemar_exact",
    "paired_success",
    "success_table",
    "plot_readouts",
    "readout_table",
    "variant_label",
    "trial_arrays",
    "wilson_interval",
]
