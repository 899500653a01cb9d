"""Reading the result files that ``mbnav.run`` writes (see docs/architecture.md, "Result files").

A *run folder* holds ``trials.csv`` and/or ``trials/NNNNNN.json`` (+ ``.npz`` arrays),
``training.npz``, ``world.json`` and ``summary.json``. A *multirun folder* holds run folders
at any depth (Hydra numbers them 0, 1, 2 …). Nothing here imports torch or PyBullet.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import pandas as pd

from mbnav.checks import fail
from mbnav.io import load_npz, loads

log = logging.getLogger(__name__)

RUN_COLUMN = "run_dir"
TRIAL_COLUMN = "trial"


def is_run_dir(path: str | Path) -> bool:
    """True if ``path`` holds a run's trial results (``trials.csv`` or a ``trials/`` folder)."""
    p = Path(path)
    return (p / "trials.csv").is_file() or (p / "trials").is_dir()


def _natural_key(p: Path) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(p))]


def find_run_dirs(path: str | Path) -> list[Path]:
    """``[path]`` if it is a run folder, else every run folder below it, in natural order."""
    p = Path(path)
    if not p.is_dir():
        raise ValueError(f"path={str(p)!r} is invalid: must be an existing results folder")
    if is_run_dir(p):
        return [p]
    runs = {q.parent for q in p.rglob("trials.csv")} | {
        q.parent for q in p.rglob("trials") if q.is_dir()
    }
    return sorted(runs, key=_natural_key)


def _bad_file(f: Path, what: str, err: Exception) -> ValueError:
    return fail("file", repr(str(f)), f"{what} ({str(err) or type(err).__name__})",
                as_typed=True)


def _trials_from_json(run: Path) -> pd.DataFrame:
    rows = []
    for f in sorted((run / "trials").glob("*.json")):
        try:
            row = loads(f.read_text())
        except (OSError, ValueError) as err:
            raise _bad_file(f, "a trial row written by mbnav.run (strict JSON)", err) from None
        if not isinstance(row, dict) or "success" not in row:
            raise _bad_file(f, "a trial row written by mbnav.run", KeyError("no key 'success'"))
        if TRIAL_COLUMN not in row and f.stem.isdigit():
            row[TRIAL_COLUMN] = int(f.stem)
        rows.append(row)
    return pd.json_normalize(rows, sep=".") if rows else pd.DataFrame()


def load_run(run_dir: str | Path) -> pd.DataFrame:
    """Trials of one run: ``trials.csv`` if present, else ``trials/*.json`` (interrupted run)."""
    run = Path(run_dir)
    csv = run / "trials.csv"
    if csv.is_file() and csv.stat().st_size > 0:
        try:
            df = pd.read_csv(csv)
            if "success" not in df.columns:
                raise KeyError("no column 'success'")
        except (ValueError, KeyError, UnicodeDecodeError, pd.errors.ParserError) as err:
            raise _bad_file(csv, "a trials table written by mbnav.run", err) from None
        on_disk = len(list((run / "trials").glob("[0-9]*.json")))
        if on_disk > len(df):
            log.warning("%s holds %d trials, %s only %d: the other %d are left out (rerun "
                        "mbnav.run there with trials=%d to include them)", run / "trials",
                        on_disk, csv.name, len(df), on_disk - len(df), on_disk)
    else:
        df = _trials_from_json(run)
    if TRIAL_COLUMN not in df.columns:
        df[TRIAL_COLUMN] = np.arange(len(df))
    df[RUN_COLUMN] = str(run.resolve())
    return df


def load_results(path: str | Path) -> pd.DataFrame:
    """All trials below ``path`` (a run folder or a multirun folder), one row per trial.

    Adds ``run_dir`` (absolute path of the trial's run folder) and, when the files lack it,
    ``trial`` (index within the run). Raises ValueError if no trials are found.
    """
    frames = [f for f in (load_run(r) for r in find_run_dirs(path)) if len(f)]
    if not frames:
        raise ValueError(f"path={str(path)!r} is invalid: must contain trials.csv or trials/*.json")
    df = pd.concat(frames, ignore_index=True, sort=False)
    if "success" in df.columns:
        df["success"] = df["success"].astype(bool)
    return add_model_columns(df)


def _short(target: object) -> str | None:
    return str(target).rsplit(".", 1)[-1] if isinstance(target, str) and target else None


def add_model_columns(df: pd.DataFrame) -> pd.DataFrame:
    """Add ``encoder``, ``readout`` (class names from ``*._target_``) and a ``model`` label.

    The label reads e.g. ``FlyHash κ=0.05`` or ``LSH``; readouts other than the stored memory
    are appended (``FlyHash κ=0.1 + MBON``). Missing optional columns are tolerated.
    """
    df = df.copy()
    for part in ("encoder", "readout"):
        col = f"{part}._target_"
        if col in df.columns and part not in df.columns:
            df[part] = df[col].map(_short)
        elif part not in df.columns:
            df[part] = None

    def label(row: pd.Series) -> str:
        name = row["encoder"] or "model"
        kappa = row.get("encoder.kappa")
        if name == "FlyHash" and kappa is not None and not pd.isna(kappa):
            name = f"{name} κ={float(kappa):g}"
        if row["readout"] and row["readout"] not in ("StoredMemory",):
            name = f"{name} + {row['readout']}"
        return name

    df["model"] = df.apply(label, axis=1) if len(df) else pd.Series(dtype=str)
    return df


def trial_arrays(run_dir: str | Path, trial: int) -> dict[str, np.ndarray]:
    """Arrays of one trial (t, x, y, theta, v, omega, d_left, d_right): ``trials/NNNNNN.npz``."""
    f = Path(run_dir) / "trials" / f"{int(trial):06d}.npz"
    if not f.is_file():
        raise ValueError(f"trial={trial} is invalid: no file {f}")
    return load_npz(f)


def load_world(run_dir: str | Path) -> dict:
    """``world.json`` of a run (World.to_dict() plus route start and end)."""
    f = Path(run_dir) / "world.json"
    if not f.is_file():
        raise ValueError(f"run_dir={str(run_dir)!r} is invalid: it has no world.json")
    return loads(f.read_text())


def load_training(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``training.npz`` of a run as a dict; adds ``t``/``x``/``y`` split from ``path`` if needed."""
    f = Path(run_dir) / "training.npz"
    if not f.is_file():
        raise ValueError(f"run_dir={str(run_dir)!r} is invalid: it has no training.npz")
    out = load_npz(f)
    if "x" not in out and "path" in out and out["path"].ndim == 2 and out["path"].shape[1] >= 3:
        out["t"], out["x"], out["y"] = out["path"][:, 0], out["path"][:, 1], out["path"][:, 2]
    return out


def load_summary(run_dir: str | Path) -> dict:
    """``summary.json`` of a run, or ``{}`` if the run has none yet."""
    f = Path(run_dir) / "summary.json"
    return loads(f.read_text()) if f.is_file() else {}


def select_model(df: pd.DataFrame, model: str, with_perfect: bool = False) -> pd.DataFrame:
    """Rows of ``model`` (a ``model`` label); with the perfect-memory rows (no N_KC) if asked.

    The paper's Fig. 3 shows one hash model across N_KC with perfect memory as "No KC".
    """
    if model not in set(df["model"]):
        raise ValueError(f"model={model!r} is invalid: must be one of {sorted(set(df['model']))}")
    keep = df["model"] == model
    if with_perfect and "encoder.n_kc" in df.columns:
        keep |= df["encoder.n_kc"].isna()
    return df[keep]


def results_path(default: str, env: str = "MBNAV_RESULTS") -> Path:
    """The results folder a notebook reads: ``$MBNAV_RESULTS`` if set, else ``default``.

    A relative path (e.g. ``outputs/multirun/paper_fig3``) is looked up in the current folder
    and its parents, so a notebook finds it whether Jupyter runs in the repository root or in
    ``notebooks/``.
    """
    import os

    p = Path(os.environ.get(env) or default)
    if p.is_absolute():
        return p
    for base in (Path.cwd(), *Path.cwd().parents):
        if (base / p).exists():
            return base / p
    return p


def pick_model(df: pd.DataFrame, preferred: str = "FlyHash κ=0.1") -> str:
    """The hash model Fig. 3 shows: ``preferred`` if present, else the first with an N_KC."""
    models = set(df["model"])
    if preferred in models:
        return preferred
    hashes = sorted(df.loc[df["encoder.n_kc"].notna(), "model"].unique()) \
        if "encoder.n_kc" in df.columns else []
    return hashes[0] if hashes else sorted(models)[0]


def route_views(path: str | Path) -> np.ndarray:
    """The stored training views (N, 726) uint8 of the first run below ``path``.

    Read from the run's ``training.npz`` (key ``views``). ValueError if no run below ``path``
    has them.
    """
    for run in find_run_dirs(path):
        f = run / "training.npz"
        if f.is_file():
            with np.load(f) as z:
                if "views" in z.files:
                    return z["views"]
    raise ValueError(f"path={str(path)!r} is invalid: no run below it has training views "
                     "(training.npz key 'views')")
