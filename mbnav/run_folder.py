"""The run folder: every file name and format of ``<run>/``, written here and read here.

Layout (docs/architecture.md, "Result files")::

    <run>/trials/000007.npz   arrays of trial 7 (written first)
    <run>/trials/000007.json  its row: trial index, flattened parameters, scalars (written last)
    <run>/trials.csv          all rows;  <run>/summary.json  aggregate over the rows
    <run>/config.json         {"params": the trial-defining parameters}
    <run>/world.json          World.to_dict() plus route;  <run>/training.npz  the route's views
    <run>/.lock               held by the process working on the folder
    <run>/previous/<time>/    what fresh=true moved aside;  <run>/trajectories.png, ...

:class:`RunFolder` names each of these files and writes and reads them; the trial files go
through :class:`TrialStore` (``RunFolder.trials()``), the lock is :class:`RunLock`
(``RunFolder.lock()``). Every file is written atomically, as strict JSON where it is JSON
(:mod:`mbnav.io`): a reader (or a rerun after SIGKILL) sees either the old file or the complete
new one. A trial counts as done when its ``.json`` parses with every key a row has, every array
of its ``.npz`` reads back (CRC-checked), and its parameters equal the current run's; a rerun
skips done trials and recomputes the rest (saying which files were corrupt), so a killed run
loses only the trials in flight. :class:`RunLock` (:class:`filelock.FileLock` on
``<run>/.lock``) keeps two processes from working on one folder at once: the second waits,
then finds the trials done.

A folder belongs to one config: ``config.json`` records every trial-defining parameter
(:func:`mbnav.results.trial_defining`) on the first run, and :meth:`RunFolder.claim` refuses,
in one line, a run whose parameters differ from it in any key (:data:`mbnav.results.NEUTRAL_KEYS`
aside). A folder of an earlier version (no ``config.json``; rows lacking keys added since)
resumes when its rows' keys plus today's defaults equal the request, and is refused the same
way otherwise. ``fresh=true`` moves what a run wrote into ``previous/<UTC time>/`` first
(:meth:`RunFolder.move_aside`); nothing is deleted.

Numpy, pandas and filelock only (no torch, PyBullet or Hydra): :mod:`mbnav.analysis` reads
through it.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Callable, Iterable, Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from filelock import FileLock, Timeout

from mbnav.config import invalid
from mbnav.io import (
    atomic_save_npz,
    atomic_write_bytes,
    atomic_write_json,
    load_npz,
    loads,
    remove_stale_temporaries,
)
from mbnav.results import (
    ABSENT,
    ROW_KEYS,
    TRIAL,
    refusal,
    same_params,
    shown,
    trial_defining,
    upgraded,
    with_defaults,
)

log = logging.getLogger(__name__)

# --- the names of a run folder's files (docs/architecture.md, "Result files") -----------------
TRIALS_DIR = "trials"              #: folder of the per-trial files
TABLE_FILE = "trials.csv"
SUMMARY_FILE = "summary.json"
CONFIG_FILE = "config.json"        #: the trial-defining parameters the folder's trials ran with
WORLD_FILE = "world.json"
TRAINING_FILE = "training.npz"
LOCK_FILE = ".lock"
PREVIOUS_DIR = "previous"          #: where fresh=true moves an earlier config's files
REPLAY_DIR = "replay"              #: where mbnav.replay writes a trial's video by default
FIGURE_FILES = ("trajectories.png", "final_positions.png")
HYDRA_DIR = ".hydra"               #: Hydra's record of the latest command (it rewrites it first)
KEPT_DIR = "accepted"              #: ``.hydra/accepted/``: the latest command run here
#: What runs and tools write into a run folder for its trials (moved aside together).
RUN_FILES = (TRIALS_DIR, TABLE_FILE, SUMMARY_FILE, CONFIG_FILE, WORLD_FILE, TRAINING_FILE,
             *FIGURE_FILES, REPLAY_DIR)
#: A trial's row file in ``trials/`` (what counts as a trial saved).
ROW_PATTERN = "[0-9]*.json"


def trial_stem(i: int) -> str:
    """File stem of trial ``i`` in ``<run>/trials/``: ``000007``."""
    return f"{int(i):06d}"


class RunFolder:
    """One run folder ``<run>/``: its file names, their writing and reading, resume and claim.

    >>> f = RunFolder("/tmp/run")
    >>> f.trial_paths(7)[0].as_posix(), f.world.name, f.replay_file(3).as_posix()
    ('/tmp/run/trials/000007.json', 'world.json', '/tmp/run/replay/000003.mp4')
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    # --- names -------------------------------------------------------------------------------
    @property
    def trials_dir(self) -> Path:
        return self.path / TRIALS_DIR

    @property
    def table(self) -> Path:
        return self.path / TABLE_FILE

    @property
    def summary(self) -> Path:
        return self.path / SUMMARY_FILE

    @property
    def config(self) -> Path:
        return self.path / CONFIG_FILE

    @property
    def world(self) -> Path:
        return self.path / WORLD_FILE

    @property
    def training(self) -> Path:
        return self.path / TRAINING_FILE

    @property
    def lock_file(self) -> Path:
        return self.path / LOCK_FILE

    @property
    def previous(self) -> Path:
        return self.path / PREVIOUS_DIR

    @property
    def figures(self) -> tuple[Path, ...]:
        """``trajectories.png``, ``final_positions.png``."""
        return tuple(self.path / n for n in FIGURE_FILES)

    def trial_paths(self, i: int) -> tuple[Path, Path]:
        """(``trials/NNNNNN.json``, ``trials/NNNNNN.npz``) of trial ``i``."""
        stem = self.trials_dir / trial_stem(i)
        return stem.with_suffix(".json"), stem.with_suffix(".npz")

    def replay_file(self, i: int, suffix: str = ".mp4") -> Path:
        """``replay/NNNNNN.mp4``: where mbnav.replay writes trial ``i`` unless told otherwise."""
        return self.path / REPLAY_DIR / f"{trial_stem(i)}{suffix}"

    # --- listing -----------------------------------------------------------------------------
    def is_run(self) -> bool:
        """True if the folder holds a run's trial results (``trials.csv`` or ``trials/``)."""
        return self.table.is_file() or self.trials_dir.is_dir()

    @staticmethod
    def find(path: str | os.PathLike) -> set[Path]:
        """Every run folder at or below ``path`` (unordered)."""
        p = Path(path)
        return {q.parent for q in p.rglob(TABLE_FILE)} | {
            q.parent for q in p.rglob(TRIALS_DIR) if q.is_dir()}

    def trials_on_disk(self) -> list[int]:
        """Indices of the trials with a row file ``NNNNNN.json`` (done or not), sorted."""
        return sorted(int(p.stem) for p in self.trials_dir.glob(ROW_PATTERN) if p.stem.isdigit())

    def count_saved(self, below: bool = False) -> int:
        """Row files in ``trials/`` (``below``: in the ``trials/`` of each subfolder, a sweep)."""
        return sum(1 for _ in self.path.glob(("*/" if below else "") + f"{TRIALS_DIR}/"
                                             + ROW_PATTERN))

    def row_files(self) -> list[Path]:
        """Every ``trials/*.json``, sorted by name (what an interrupted run's table is made of)."""
        return sorted(self.trials_dir.glob("*.json"))

    def result_files(self) -> list[Path]:
        """``trials.csv`` and every ``trials/*.json`` that exist (their times date the run)."""
        return [f for f in [self.table, *self.trials_dir.glob("*.json")] if f.is_file()]

    # --- writing -----------------------------------------------------------------------------
    def write_world(self, world: Mapping[str, Any]) -> Path:
        """``world.json``: ``World.to_dict()`` plus ``route`` (name, start, end, length)."""
        atomic_write_json(self.world, world)
        return self.world

    def write_training(self, path: np.ndarray, snapshot_poses: np.ndarray,
                       views: np.ndarray) -> Path:
        """``training.npz``: ``path`` (T, 4) [t, x, y, θ], its columns ``t``, ``x``, ``y``,
        ``theta``, ``snapshot_poses`` (N, 3) and ``views`` (N, 726) uint8."""
        path = np.asarray(path)
        atomic_save_npz(self.training, {
            "path": path, "t": path[:, 0], "x": path[:, 1], "y": path[:, 2], "theta": path[:, 3],
            "snapshot_poses": np.asarray(snapshot_poses), "views": np.asarray(views)})
        return self.training

    def write_table(self, rows: Iterable[Mapping[str, Any]]) -> Path:
        """``trials.csv``: one row per trial, columns in first-seen order, sorted by trial."""
        df = pd.DataFrame(sorted(rows, key=lambda r: r[TRIAL]))
        atomic_write_bytes(self.table, df.to_csv(index=False).encode())
        return self.table

    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        """``summary.json`` (:func:`mbnav.results.summarize` plus ``params``, ``note``)."""
        atomic_write_json(self.summary, summary)
        return self.summary

    def write_config(self, params: Mapping[str, Any]) -> Path:
        """``config.json``: ``{"params": <trial-defining params>}``."""
        atomic_write_json(self.config, {"params": trial_defining(params)})
        return self.config

    # --- reading (plain: callers that name a bad file their own way check first) -------------
    def read_world(self) -> Any:
        return loads(self.world.read_text())

    def read_training(self) -> dict[str, np.ndarray]:
        return load_npz(self.training)

    def read_summary(self) -> dict:
        """``summary.json``, or ``{}`` if the run has none yet."""
        return loads(self.summary.read_text()) if self.summary.is_file() else {}

    def read_trial_arrays(self, i: int) -> dict[str, np.ndarray]:
        return load_npz(self.trial_paths(i)[1])

    def read_config(self) -> dict[str, Any] | None:
        """The trial-defining params recorded in ``config.json`` (None if absent); one-line
        ValueError if it is not a recorded config."""
        if not self.config.exists():
            return None
        try:
            data = loads(self.config.read_bytes())
            if not isinstance(data, dict) or not isinstance(data.get("params"), dict):
                raise ValueError("no 'params' object")
        except (OSError, ValueError) as err:  # UnicodeDecodeError, JSONDecodeError: ValueErrors
            raise invalid("hydra.run.dir", self.path, f"its {CONFIG_FILE} is not a recorded "
                          f"config ({str(err).splitlines()[0] if str(err) else type(err).__name__})"
                          "; move it aside or use another folder", as_typed=True) from None
        return data["params"]

    # --- trials, lock, layout, claim ---------------------------------------------------------
    def trials(self) -> TrialStore:
        """The trial store (``trials/`` created, stale temporaries of a killed writer removed)."""
        return TrialStore(self.path)

    def lock(self) -> RunLock:
        return RunLock(self.path)

    def _must_be(self, name: str, *, file: bool) -> None:
        """One-line ValueError unless ``name`` is absent or a file (``file``) / a folder."""
        path = self.path / name
        if not (path.exists() or path.is_symlink()):
            return
        if path.is_file() if file else path.is_dir():
            return
        what = ("a folder" if path.is_dir() else "a file" if path.is_file()
                else "a broken link" if not path.exists() else "a special file")
        raise invalid("hydra.run.dir", self.path, f"its {name} is {what}, not "
                      f"{'a file' if file else 'a folder'}; move it aside or use another folder",
                      as_typed=True)

    def check_layout(self) -> dict[str, Any] | None:
        """Check what the folder already holds before anything is computed: ``trials/`` and
        ``previous/`` are folders, every other file of a run is a file, ``config.json`` a
        recorded config. Returns the recorded trial-defining params (None if there is no
        ``config.json``); one-line ValueError otherwise."""
        for name in RUN_FILES:
            self._must_be(name, file=name not in (TRIALS_DIR, REPLAY_DIR))
        self._must_be(PREVIOUS_DIR, file=False)
        self._must_be(LOCK_FILE, file=True)
        return self.read_config()

    def move_aside(self) -> Path | None:
        """Move every file of :data:`RUN_FILES` into ``previous/<UTC time>/``, with
        ``.hydra/accepted/`` as its ``.hydra/`` (renames, nothing deleted); return that folder,
        or None when there was nothing to move."""
        run_dir = self.path
        present = [n for n in RUN_FILES if (run_dir / n).exists() or (run_dir / n).is_symlink()]
        if not present:
            return None
        self._must_be(PREVIOUS_DIR, file=False)
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        dest, k = self.previous / stamp, 1
        while dest.exists():
            k += 1
            dest = self.previous / f"{stamp}-{k}"
        dest.mkdir(parents=True)
        for name in present:
            os.rename(run_dir / name, dest / name)
        kept = run_dir / HYDRA_DIR / KEPT_DIR      # Hydra's record of the command that ran them
        if kept.is_dir():
            os.rename(kept, dest / HYDRA_DIR)
        log.warning("fresh=true: moved %s of %s aside into %s", ", ".join(present), run_dir, dest)
        return dest

    def keep_hydra_record(self) -> None:
        """Copy Hydra's record (``.hydra/*.yaml``) of a command the folder took into
        ``.hydra/accepted/``: Hydra rewrites ``.hydra/`` before any check, even for a command
        that is then refused, and :meth:`restore_hydra_record` puts this copy back."""
        src = self.path / HYDRA_DIR
        if not src.is_dir() or (src / KEPT_DIR).is_file():
            return
        (src / KEPT_DIR).mkdir(exist_ok=True)
        for f in src.glob("*.yaml"):
            atomic_write_bytes(src / KEPT_DIR / f.name, f.read_bytes())

    def restore_hydra_record(self) -> bool:
        """Put back the ``.hydra/*.yaml`` kept by :meth:`keep_hydra_record` (after a refusal);
        False where none was kept (a folder of an earlier version, or a run outside Hydra)."""
        kept = self.path / HYDRA_DIR / KEPT_DIR
        if not kept.is_dir():
            return False
        for f in kept.glob("*.yaml"):
            atomic_write_bytes(kept.parent / f.name, f.read_bytes())
        return True

    def claim(self, params: Mapping[str, Any], default: Callable[[str], Any] | None = None,
              fresh: bool = False) -> dict | None:
        """Make this the folder of ``params`` (a trial's flattened params), before anything is
        computed, under :class:`RunLock`: ``fresh`` moves an earlier run's files aside
        (:meth:`move_aside`); :meth:`check_layout` refuses odd files; a recorded
        ``config.json`` whose params, plus ``default(key)`` for keys added since, differ from
        ``params`` while the folder holds trial files is refused
        (:func:`mbnav.results.refusal`). Returns the recorded params (None: none recorded; the
        caller checks the rows of such a folder, then :meth:`write_config`)."""
        if fresh:
            self.move_aside()
        recorded = self.check_layout()
        if recorded is None:
            return None
        want = trial_defining(params)
        had = with_defaults(upgraded(recorded), want, default)
        key = same_params(had, want)
        if key is not None:
            if any(self.trials_dir.glob(ROW_PATTERN)):
                raise refusal(self.path, key, had.get(key, ABSENT), want.get(key, ABSENT))
            log.info("%s holds no trials of its recorded config (%s=%s); recording this run's",
                     self.path, key, shown(had.get(key, ABSENT)))
        return recorded


class TrialStore:
    """``<run>/trials/``: one ``NNNNNN.json`` + ``NNNNNN.npz`` pair per finished trial."""

    def __init__(self, run_dir: str | os.PathLike) -> None:
        self.folder = RunFolder(run_dir)
        self.dir = self.folder.trials_dir
        self.dir.mkdir(parents=True, exist_ok=True)
        for tmp in remove_stale_temporaries(self.dir):   # left by a process killed mid-write
            log.warning("removed %s, a temporary file left by a killed writer", tmp)

    def paths(self, i: int) -> tuple[Path, Path]:
        return self.folder.trial_paths(i)

    def on_disk(self) -> list[int]:
        """Indices of the trials with a ``.json`` file (done or not)."""
        return self.folder.trials_on_disk()

    def load(self, i: int, keys: Iterable[str] = ()) -> dict | None:
        """Row of trial ``i`` if both its files are whole, else None (a corrupt file is said).

        Whole: the JSON is strict, a dict for trial ``i`` with ``ROW_KEYS`` and ``keys``; every
        array of the ``.npz`` reads back."""
        js, npz = self.paths(i)
        if not js.exists():
            return None
        try:
            row = loads(js.read_text())
            if not isinstance(row, dict) or row.get(TRIAL) != i:
                raise ValueError(f"{js} is corrupt (not the row of trial {i})")
            missing = [k for k in (*ROW_KEYS, *keys) if k not in row]
            if missing:
                raise ValueError(f"{js} is corrupt (no key {missing[0]!r})")
        except (OSError, ValueError) as err:   # UnicodeDecodeError is a ValueError
            text = str(err) if str(err).startswith(str(js)) else f"{js} is corrupt ({err})"
            log.warning("trial %d will be recomputed: %s", i, text.splitlines()[0])
            return None
        try:
            load_npz(npz)
        except (OSError, ValueError) as err:
            log.warning("trial %d will be recomputed: %s", i, str(err).splitlines()[0])
            return None
        return row

    def done(self, params_of: Callable[[int], Mapping[str, Any]],
             indices: Iterable[int], default: Callable[[str], Any] | None = None
             ) -> dict[int, dict]:
        """Rows of the trials in ``indices`` already done (an int n means 0..n-1). A key of the
        current params that a row lacks (added to the config since) counts at ``default(key)``,
        and the row returned holds it; ValueError (:func:`mbnav.results.refusal`) if a row's
        params differ."""
        rows = {}
        for i in (range(indices) if isinstance(indices, int) else indices):
            want = params_of(i)
            row = self.load(i)
            if row is None:
                continue
            row = upgraded(row)            # an old scanning MBON's row in today's keys
            had = with_defaults({k: row[k] for k in want if k in row}, want, default)
            key = same_params(had, want)
            if key is not None:
                raise refusal(self.folder.path, key, had[key], want[key])
            rows[i] = {**row, **{k: v for k, v in had.items() if k not in row}}
        return rows

    def done_and_beyond(self, params_of: Callable[[int], Mapping[str, Any]], n: int,
                        default: Callable[[str], Any] | None = None
                        ) -> tuple[dict[int, dict], str | None]:
        """Done rows of trials 0..n-1, plus those finished beyond n by an earlier, longer run
        (they stay in the table; the note, also logged, says so)."""
        rows = self.done(params_of, [*range(n), *(i for i in self.on_disk() if i >= n)],
                         default)
        beyond = sorted(i for i in rows if i >= n)
        if not beyond:
            return rows, None
        note = (f"trials={n}, but the folder also holds {len(beyond)} finished trial(s) "
                f"{beyond[0]}..{beyond[-1]} of the same config: the table and summary include "
                "them")
        log.warning(note)
        return rows, note

    def write(self, i: int, row: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> None:
        """Arrays first, row last: the ``.json`` marks the trial done. Refuses non-finite rows."""
        bad = next((k for k, v in row.items() if isinstance(v, float) and not math.isfinite(v)),
                   None)
        if bad is not None:
            raise RuntimeError(f"trial {i}: {bad}={row[bad]} is not finite; nothing written")
        js, npz = self.paths(i)
        atomic_save_npz(npz, arrays)
        atomic_write_json(js, {TRIAL: i, **row})


class RunLock:
    """An exclusive lock (:class:`filelock.FileLock`) on ``<run>/.lock`` for a ``with`` block.

    A second process on the same folder waits (saying so once on the log) until the first is
    done; the lock goes with the process (an OS lock on the open file), so a killed holder never
    leaves the folder locked. ``.lock`` must be a file (one-line ValueError otherwise)."""

    def __init__(self, run_dir: str | os.PathLike) -> None:
        self.folder = RunFolder(run_dir)
        self.path = self.folder.lock_file
        self._lock = FileLock(self.path)

    def __enter__(self) -> RunLock:
        self.folder._must_be(LOCK_FILE, file=True)
        try:
            self._lock.acquire(timeout=0)
        except Timeout:
            log.warning("%s is in use by another process; waiting for it to finish",
                        self.path.parent)
            self._lock.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self._lock.release()
