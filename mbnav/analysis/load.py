"""Reading the result files that ``mbnav.run`` writes (see docs/architecture.md, "Result files").

A *run folder* (:class:`mbnav.run_folder.RunFolder`, which names its files) holds
``trials.csv`` and/or ``trials/NNNNNN.json`` (+ ``.npz`` arrays), ``training.npz``,
``world.json`` and ``summary.json``. A *multirun folder* holds run folders
at any depth (Hydra numbers them 0, 1, 2 …). A *packed folder* (``pack.json``, written by
:func:`mbnav.analysis.pack.pack_results`) holds a sweep's trial table and a few trajectories:
every reader here takes it where it takes the sweep. Its runs' ``run_dir`` are
``<packed folder>/<run's path in the sweep>``, paths that need not exist: :func:`trial_arrays`,
:func:`load_world`, :func:`load_training` and :func:`load_summary` read them from the pack.
Nothing here imports torch or PyBullet.
"""

from __future__ import annotations

import functools
import logging
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from mbnav.config import fail, invalid
from mbnav.io import load_npz, loads
from mbnav.run_folder import TABLE_FILE, TRAINING_FILE, TRIALS_DIR, WORLD_FILE, RunFolder

log = logging.getLogger(__name__)

RUN_COLUMN = "run_dir"
TRIAL_COLUMN = "trial"

PACK_FILE = "pack.json"
PACK_FORMAT = 1
PACK_TRIALS = "trials.csv.gz"
PACK_TRAJECTORIES = "trajectories.npz"


def is_packed(path: str | Path) -> bool:
    """True if ``path`` is a packed results folder (it holds ``pack.json``)."""
    return (Path(path) / PACK_FILE).is_file()


def trajectory_key(run_index: int, trial: int, name: str) -> str:
    """Key of one array of one trial in a pack's ``trajectories.npz``."""
    return f"r{int(run_index):04d}_t{int(trial):06d}_{name}"


@functools.lru_cache(maxsize=8)
def _pack_index(root: str, mtime_ns: int) -> dict:
    f = Path(root) / PACK_FILE
    try:
        index = loads(f.read_text())
        if index.get("format") != PACK_FORMAT or not isinstance(index.get("runs"), list):
            raise KeyError(f"format {index.get('format')!r}, expected {PACK_FORMAT}")
    except (OSError, ValueError, KeyError, AttributeError) as err:
        raise _bad_file(f, "a pack index written by mbnav.analysis.pack", err) from None
    index["by_name"] = {e["name"]: (i, e) for i, e in enumerate(index["runs"])}
    return index


def _index_of(root: Path) -> dict:
    return _pack_index(str(root.resolve()), (root / PACK_FILE).stat().st_mtime_ns)


@functools.lru_cache(maxsize=4)
def _pack_trajectories(path: str, mtime_ns: int) -> dict[str, np.ndarray]:
    return load_npz(path)


def _packed_run(run_dir: str | Path) -> tuple[Path, int, dict] | None:
    """(pack root, run index, run entry) if ``run_dir`` names a run of a packed folder."""
    p = Path(run_dir)
    if p.is_dir() and is_run_dir(p):
        return None
    for root in (p, *p.parents):
        if is_packed(root):
            rel = p.resolve().relative_to(root.resolve()).as_posix() if p != root else "."
            found = _index_of(root)["by_name"].get(rel or ".")
            if found is None:
                raise fail("run_dir", repr(str(run_dir)), "a run of the packed folder "
                           f"{str(root)!r}", as_typed=True)
            return root, found[0], found[1]
    return None


def _packed_runs(root: Path) -> list[Path]:
    return [root if e["name"] == "." else root / e["name"] for e in _index_of(root)["runs"]]


# pandas 3 parses floats exactly by default (and deprecates the argument); pandas 2 needs it
_ROUND_TRIP = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


def _load_packed(root: Path) -> pd.DataFrame:
    f = root / PACK_TRIALS
    try:
        df = pd.read_csv(f, dtype={RUN_COLUMN: str}, **_ROUND_TRIP)
        if "success" not in df.columns or RUN_COLUMN not in df.columns:
            raise KeyError("no column 'success' or 'run_dir'")
    except (OSError, EOFError, ValueError, KeyError, UnicodeDecodeError,
            pd.errors.ParserError) as err:
        raise _bad_file(f, "a packed trials table written by mbnav.analysis.pack", err) from None
    base = root.resolve()
    df[RUN_COLUMN] = [str(base) if r == "." else str(base / r) for r in df[RUN_COLUMN]]
    return df


def is_run_dir(path: str | Path) -> bool:
    """True if ``path`` holds a run's trial results (``trials.csv`` or a ``trials/`` folder)."""
    return RunFolder(path).is_run()


def _natural_key(p: Path) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(p))]


def find_run_dirs(path: str | Path) -> list[Path]:
    """``[path]`` if it is a run folder, else every run folder below it, in natural order."""
    p = Path(path)
    if not p.is_dir():
        raise fail("path", repr(str(p)), "an existing results folder", as_typed=True)
    if is_packed(p):
        return _packed_runs(p)
    if is_run_dir(p):
        return [p]
    return sorted(RunFolder.find(p), key=_natural_key)


def _bad_file(f: Path, what: str, err: Exception) -> ValueError:
    return fail("file", repr(str(f)), f"{what} ({str(err) or type(err).__name__})",
                as_typed=True)


def _trials_from_json(run: Path) -> pd.DataFrame:
    rows = []
    for f in RunFolder(run).row_files():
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
    folder = RunFolder(run)
    csv = folder.table
    if csv.is_file() and csv.stat().st_size > 0:
        try:
            df = pd.read_csv(csv)
            if "success" not in df.columns:
                raise KeyError("no column 'success'")
        except (ValueError, KeyError, UnicodeDecodeError, pd.errors.ParserError) as err:
            raise _bad_file(csv, "a trials table written by mbnav.run", err) from None
        on_disk = folder.count_saved()
        if on_disk > len(df):
            log.warning("%s holds %d trials, %s only %d: the other %d are left out (rerun "
                        "mbnav.run there with trials=%d to include them)", folder.trials_dir,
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
    ``trial`` (index within the run). Raises ValueError if no trials are found. ``path`` may be
    a packed folder (:mod:`mbnav.analysis.pack`), or one of its runs' ``run_dir``: the same rows
    and columns, plus ``final_x`` and ``final_y``. Rows of a scanning MBON written before
    steering was a config group read as today's (:func:`.readouts.with_steering_columns`).
    """
    packed_run = None if Path(path).is_dir() else _packed_run(path)
    if packed_run is not None:      # one run of a packed folder: its rows
        df = _load_packed(packed_run[0])
        df = df[df[RUN_COLUMN] == str(Path(path).resolve())].reset_index(drop=True)
    elif Path(path).is_dir() and is_packed(path):
        df = _load_packed(Path(path))
    else:
        frames = [f for f in (load_run(r) for r in find_run_dirs(path)) if len(f)]
        if not frames:
            raise fail("path", repr(str(path)), f"contain {TABLE_FILE} or {TRIALS_DIR}/*.json",
                       as_typed=True)
        df = pd.concat(frames, ignore_index=True, sort=False)
    if "success" in df.columns:
        df["success"] = df["success"].astype(bool)
    from .readouts import with_steering_columns  # old folders' scanning MBON: today's columns

    return add_model_columns(with_steering_columns(df))


def _short(target: object) -> str | None:
    return str(target).rsplit(".", 1)[-1] if isinstance(target, str) and target else None


def add_model_columns(df: pd.DataFrame) -> pd.DataFrame:
    """Add ``encoder``, ``readout`` (class names from ``*._target_``) and a ``model`` label.

    The label reads e.g. ``FlyHash κ=0.05`` or ``LSH``; readouts other than the stored memory
    are appended (``FlyHash κ=0.1 + MBON``), and so is ``steering=scan`` (``+ MBON + scan``).
    Missing optional columns are tolerated.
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
        if _short(row.get("steering._target_")) == "ScanSteering":     # steering=scan
            name = f"{name} + scan"
        return name

    df["model"] = df.apply(label, axis=1) if len(df) else pd.Series(dtype=str)
    return df


def trial_arrays(run_dir: str | Path, trial: int) -> dict[str, np.ndarray]:
    """Arrays of one trial (t, x, y, theta, v, omega, d_left, d_right): ``trials/NNNNNN.npz``
    (in a packed folder: its ``trajectories.npz``, which holds the first trials of each run)."""
    packed = _packed_run(run_dir)
    if packed is not None:
        root, i, entry = packed
        if int(trial) not in entry.get("trajectories", []):
            kept = entry.get("trajectories", [])
            shown = f"{kept[0]}–{kept[-1]}" if kept else "none"
            raise fail("trial", trial, f"a trial whose arrays the packed folder {str(root)!r} "
                       f"keeps for this run (trials {shown})", as_typed=True)
        f = root / PACK_TRAJECTORIES
        arrays = _pack_trajectories(str(f.resolve()), f.stat().st_mtime_ns)
        prefix = trajectory_key(i, trial, "")
        return {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}
    f = RunFolder(run_dir).trial_paths(int(trial))[1]
    if not f.is_file():
        raise invalid("trial", trial, f"no file {f}", as_typed=True)
    return load_npz(f)


def _packed_file(run_dir: str | Path, kind: str) -> Path | None:
    """The pack's file of ``kind`` ("world", "training") for a packed run, else None."""
    packed = _packed_run(run_dir)
    if packed is None:
        return None
    root, _, entry = packed
    return root / entry[kind] if kind in entry else root / f"no-{kind}"


def load_world(run_dir: str | Path) -> dict:
    """``world.json`` of a run (World.to_dict() plus route start and end)."""
    f = _packed_file(run_dir, "world") or RunFolder(run_dir).world
    if not f.is_file():
        raise invalid("run_dir", repr(str(run_dir)), f"it has no {WORLD_FILE}", as_typed=True)
    return loads(f.read_text())


def load_training(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``training.npz`` of a run as a dict; adds ``t``/``x``/``y`` split from ``path`` if needed."""
    f = _packed_file(run_dir, "training") or RunFolder(run_dir).training
    if not f.is_file():
        raise invalid("run_dir", repr(str(run_dir)), f"it has no {TRAINING_FILE}",
                      as_typed=True)
    out = load_npz(f)
    if "x" not in out and "path" in out and out["path"].ndim == 2 and out["path"].shape[1] >= 3:
        out["t"], out["x"], out["y"] = out["path"][:, 0], out["path"][:, 1], out["path"][:, 2]
    return out


def load_summary(run_dir: str | Path) -> dict:
    """``summary.json`` of a run, or ``{}`` if the run has none yet."""
    packed = _packed_run(run_dir)
    if packed is not None:
        return dict(packed[2].get("summary") or {})
    return RunFolder(run_dir).read_summary()


def select_model(df: pd.DataFrame, model: str, with_perfect: bool = False) -> pd.DataFrame:
    """Rows of ``model`` (a ``model`` label); with the perfect-memory rows (no N_KC) if asked.

    The paper's Fig. 3 shows one hash model across N_KC with perfect memory as "No KC".
    """
    if model not in set(df["model"]):
        raise fail("model", repr(model), f"one of {sorted(set(df['model']))}", as_typed=True)
    keep = df["model"] == model
    if with_perfect and "encoder.n_kc" in df.columns:
        keep |= df["encoder.n_kc"].isna()
    return df[keep]


def repo_root() -> Path | None:
    """The source checkout this package runs from (the folder with ``pyproject.toml`` above
    ``mbnav/``), or None for an installed package."""
    root = Path(__file__).resolve().parents[2]
    return root if (root / "pyproject.toml").is_file() and (root / "mbnav").is_dir() else None


def results_path(default: str | Path, env: str = "MBNAV_RESULTS") -> Path:
    """The results folder a notebook section reads: ``$<env>`` if set, else ``default``.

    A relative path (e.g. ``docs/results/paper_fig3``) is looked up in the current folder and
    its parents, then in the checkout the package runs from, so a notebook finds it whether
    Jupyter runs in the repository root, in ``notebooks/`` or elsewhere. Give each section its
    own ``env`` when a notebook reads several sweeps. Returns the path as given when nothing
    matches (``load_results`` then names it).
    """
    if not isinstance(env, str) or not env:
        raise fail("env", repr(env), "a non-empty environment variable name", as_typed=True)
    p = Path(os.environ.get(env) or default)
    if p.is_absolute():
        return p
    root = repo_root()
    for base in (Path.cwd(), *Path.cwd().parents, *([root] if root else [])):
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
        f = _packed_file(run, "training") or RunFolder(run).training
        if f.is_file():
            with np.load(f) as z:
                if "views" in z.files:
                    return z["views"]
    raise invalid("path", repr(str(path)), "no run below it has training views "
                  f"({TRAINING_FILE} key 'views')", as_typed=True)
