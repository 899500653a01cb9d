"""Result files of one run folder: atomic writes, per-trial files, resume, trials.csv, summary.

Layout (docs/architecture.md, "Result files")::

    <run>/trials/000007.npz   arrays of trial 7 (written first)
    <run>/trials/000007.json  its row: trial index, flattened parameters, scalars (written last)
    <run>/trials.csv          all rows;  <run>/summary.json  aggregate over the rows

Every file is written atomically, as strict JSON where it is JSON (:mod:`mbnav.io`): a reader
(or a rerun after SIGKILL) sees either the old file or the complete new one. A trial counts as
done when its ``.json`` parses with every key a row has, every array of its ``.npz`` reads back
(CRC-checked), and its parameters equal the current run's; a rerun skips done trials and
recomputes the rest (saying which files were corrupt), so a killed run loses only the trials in
flight. :class:`RunLock` (:class:`filelock.FileLock` on ``<run>/.lock``) keeps two processes
from working on one folder at once: the second waits, then finds the trials done.

A folder belongs to one config: ``<run>/config.json`` records every trial-defining parameter
(:func:`trial_defining`) on the first run, and :func:`claim` refuses, in one line, a run whose
parameters differ from it in any key (:data:`NEUTRAL_KEYS` aside). A folder of an earlier version
(no ``config.json``; rows lacking keys added since) resumes when its rows' keys plus today's
defaults equal the request, and is refused the same way otherwise. ``fresh=true`` moves what a
run wrote into ``<run>/previous/<UTC time>/`` first (:func:`move_aside`); nothing is deleted.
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
from mbnav.io import (  # noqa: F401  (re-exported: results.atomic_write_json, ...)
    atomic_save_npz,
    atomic_write_bytes,
    atomic_write_json,
    dumps,
    load_npz,
    loads,
    remove_stale_temporaries,
)

log = logging.getLogger(__name__)

#: Parameters that do not change a trial's outcome; a rerun may change them and still resume.
#: (readout.codec: compressed items give bit-identical novelties; frame only draws figures;
#: fresh only says whether to move an earlier config's files aside.)
NEUTRAL_KEYS = ("trials", "threads", "figures", "frame", "cache_dir", "readout.codec", "fresh")
TRIAL = "trial"

# --- the names of a run folder's files (docs/architecture.md, "Result files") -----------------
TRIALS_DIR = "trials"              #: folder of the per-trial files
TABLE_FILE = "trials.csv"
SUMMARY_FILE = "summary.json"
CONFIG_FILE = "config.json"        #: the trial-defining parameters the folder's trials ran with
WORLD_FILE = "world.json"
TRAINING_FILE = "training.npz"
LOCK_FILE = ".lock"
PREVIOUS_DIR = "previous"          #: where fresh=true moves an earlier config's files
FIGURE_FILES = ("trajectories.png", "final_positions.png")
#: What runs and tools write into a run folder for its trials (moved aside together).
RUN_FILES = (TRIALS_DIR, TABLE_FILE, SUMMARY_FILE, CONFIG_FILE, WORLD_FILE, TRAINING_FILE,
             *FIGURE_FILES, "replay")


def trial_stem(i: int) -> str:
    """File stem of trial ``i`` in ``<run>/trials/``: ``000007``."""
    return f"{int(i):06d}"


class _Absent:
    """A key a config or row does not hold (and whose default is unknown)."""

    def __repr__(self) -> str:
        return "(unset)"


ABSENT = _Absent()


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict → ``{"encoder.n_kc": 8000, ...}``; lists become JSON text (one CSV cell)."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            out[name] = dumps(list(value))
        else:
            out[name] = value
    return out


def same_params(a: Mapping[str, Any], b: Mapping[str, Any]) -> str | None:
    """None if ``a`` and ``b`` agree on every outcome-relevant key, else the first differing key
    (a key only one of them holds differs)."""
    for key in sorted(set(a) | set(b)):
        if key in NEUTRAL_KEYS:
            continue
        va, vb = a.get(key, ABSENT), b.get(key, ABSENT)
        if va != vb and not (_isnan(va) and _isnan(vb)):
            return key
    return None


def trial_defining(params: Mapping[str, Any]) -> dict[str, Any]:
    """The keys of a trial's flattened ``params`` that define the folder's trials: all but
    :data:`NEUTRAL_KEYS` and ``encoder.seed`` (``seed + trial``, the trial's own)."""
    return {k: v for k, v in params.items() if k not in NEUTRAL_KEYS and k != "encoder.seed"}


def with_defaults(recorded: Mapping[str, Any], want: Iterable[str],
                  default: Callable[[str], Any] | None) -> dict[str, Any]:
    """``recorded`` plus, for each key of ``want`` it lacks, ``default(key)`` (a key added to
    the config after it was recorded; :data:`ABSENT` where no default is known)."""
    out = dict(recorded)
    for key in want:
        if key not in out:
            out[key] = ABSENT if default is None else default(key)
    return out


def _shown(value: Any) -> str:
    """A value as typed in an override: true, null, 0.5, mbnav.models.MBON."""
    if value is ABSENT:
        return repr(value)
    if isinstance(value, bool) or value is None:
        return dumps(value)
    return str(value)


def refusal(run_dir: str | Path, key: str, old: Any, new: Any) -> ValueError:
    """The one-line ValueError of a folder that holds another config's trials."""
    return invalid("hydra.run.dir", run_dir, f"it holds trials run with {key}={_shown(old)}, "
                   f"not {_shown(new)}; rerun with fresh=true to move them aside, or use another "
                   "folder", as_typed=True)


def _isnan(x: Any) -> bool:
    return isinstance(x, float) and math.isnan(x)


#: Keys every trial row holds besides its parameters (a row without them is a corrupt file).
ROW_KEYS = (TRIAL, "success", "final_distance")


class TrialStore:
    """``<run>/trials/``: one ``NNNNNN.json`` + ``NNNNNN.npz`` pair per finished trial."""

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir) / TRIALS_DIR
        self.dir.mkdir(parents=True, exist_ok=True)
        for tmp in remove_stale_temporaries(self.dir):   # left by a process killed mid-write
            log.warning("removed %s, a temporary file left by a killed writer", tmp)

    def paths(self, i: int) -> tuple[Path, Path]:
        stem = self.dir / trial_stem(i)
        return stem.with_suffix(".json"), stem.with_suffix(".npz")

    def on_disk(self) -> list[int]:
        """Indices of the trials with a ``.json`` file (done or not)."""
        return sorted(int(p.stem) for p in self.dir.glob("[0-9]*.json") if p.stem.isdigit())

    def load(self, i: int, keys: Iterable[str] = ()) -> dict | None:
        """Row of trial ``i`` if both its files are whole, else None (a corrupt file is said).

        Whole: the JSON is strict, a dict for trial ``i`` with :data:`ROW_KEYS` and ``keys``; every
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
        and the row returned holds it; ValueError (:func:`refusal`) if a row's params differ."""
        rows = {}
        for i in (range(indices) if isinstance(indices, int) else indices):
            want = params_of(i)
            row = self.load(i)
            if row is None:
                continue
            had = with_defaults({k: row[k] for k in want if k in row}, want, default)
            key = same_params(had, want)
            if key is not None:
                raise refusal(self.dir.parent, key, had[key], want[key])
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

    def __init__(self, run_dir: str | Path) -> None:
        self.path = Path(run_dir) / LOCK_FILE
        self._lock = FileLock(self.path)

    def __enter__(self) -> RunLock:
        _must_be(self.path.parent, LOCK_FILE, file=True)
        try:
            self._lock.acquire(timeout=0)
        except Timeout:
            log.warning("%s is in use by another process; waiting for it to finish",
                        self.path.parent)
            self._lock.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self._lock.release()


def _must_be(run_dir: Path, name: str, *, file: bool) -> None:
    """One-line ValueError unless ``run_dir/name`` is absent or a file (``file``) / a folder."""
    path = run_dir / name
    if not (path.exists() or path.is_symlink()):
        return
    if path.is_file() if file else path.is_dir():
        return
    what = ("a folder" if path.is_dir() else "a file" if path.is_file()
            else "a broken link" if not path.exists() else "a special file")
    raise invalid("hydra.run.dir", run_dir, f"its {name} is {what}, not "
                  f"{'a file' if file else 'a folder'}; move it aside or use another folder",
                  as_typed=True)


def check_layout(run_dir: str | Path) -> dict[str, Any] | None:
    """Check what a run folder already holds before anything is computed: ``trials/`` and
    ``previous/`` are folders, every other file of a run is a file, ``config.json`` a recorded
    config. Returns the recorded trial-defining params (None if there is no ``config.json``);
    one-line ValueError otherwise."""
    run_dir = Path(run_dir)
    for name in RUN_FILES:
        _must_be(run_dir, name, file=name not in (TRIALS_DIR, "replay"))
    _must_be(run_dir, PREVIOUS_DIR, file=False)
    _must_be(run_dir, LOCK_FILE, file=True)
    return read_config(run_dir)


def read_config(run_dir: str | Path) -> dict[str, Any] | None:
    """The trial-defining params recorded in ``<run>/config.json`` (None if absent)."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.exists():
        return None
    try:
        data = loads(path.read_bytes())
        if not isinstance(data, dict) or not isinstance(data.get("params"), dict):
            raise ValueError("no 'params' object")
    except (OSError, ValueError) as err:   # UnicodeDecodeError, JSONDecodeError are ValueErrors
        raise invalid("hydra.run.dir", run_dir, f"its {CONFIG_FILE} is not a recorded config "
                      f"({str(err).splitlines()[0] if str(err) else type(err).__name__}); move "
                      "it aside or use another folder", as_typed=True) from None
    return data["params"]


def write_config(run_dir: str | Path, params: Mapping[str, Any]) -> Path:
    """``<run>/config.json``: ``{"params": <trial-defining params>}``, written atomically."""
    path = Path(run_dir) / CONFIG_FILE
    atomic_write_json(path, {"params": trial_defining(params)})
    return path


def move_aside(run_dir: str | Path) -> Path | None:
    """Move every file of :data:`RUN_FILES` in ``run_dir`` into ``<run>/previous/<UTC time>/``,
    with ``.hydra/accepted/`` as its ``.hydra/`` (renames, nothing deleted); return that folder,
    or None when there was nothing to move."""
    run_dir = Path(run_dir)
    present = [n for n in RUN_FILES if (run_dir / n).exists() or (run_dir / n).is_symlink()]
    if not present:
        return None
    _must_be(run_dir, PREVIOUS_DIR, file=False)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    dest, k = run_dir / PREVIOUS_DIR / stamp, 1
    while dest.exists():
        k += 1
        dest = run_dir / PREVIOUS_DIR / f"{stamp}-{k}"
    dest.mkdir(parents=True)
    for name in present:
        os.rename(run_dir / name, dest / name)
    kept = run_dir / HYDRA_DIR / KEPT_DIR      # Hydra's record of the command that ran them
    if kept.is_dir():
        os.rename(kept, dest / HYDRA_DIR)
    log.warning("fresh=true: moved %s of %s aside into %s", ", ".join(present), run_dir, dest)
    return dest


HYDRA_DIR = ".hydra"          #: Hydra's record of the latest command (it rewrites it first)
KEPT_DIR = "accepted"         #: ``.hydra/accepted/``: the record of the latest command run here


def keep_hydra_record(run_dir: str | Path) -> None:
    """Copy Hydra's record (``.hydra/*.yaml``) of a command the folder took into
    ``.hydra/accepted/``: Hydra rewrites ``.hydra/`` before any check, even for a command that
    is then refused, and :func:`restore_hydra_record` puts this copy back."""
    src = Path(run_dir) / HYDRA_DIR
    if not src.is_dir() or (src / KEPT_DIR).is_file():
        return
    (src / KEPT_DIR).mkdir(exist_ok=True)
    for f in src.glob("*.yaml"):
        atomic_write_bytes(src / KEPT_DIR / f.name, f.read_bytes())


def restore_hydra_record(run_dir: str | Path) -> bool:
    """Put back the ``.hydra/*.yaml`` kept by :func:`keep_hydra_record` (after a refusal);
    False where none was kept (a folder of an earlier version, or a run outside Hydra)."""
    kept = Path(run_dir) / HYDRA_DIR / KEPT_DIR
    if not kept.is_dir():
        return False
    for f in kept.glob("*.yaml"):
        atomic_write_bytes(kept.parent / f.name, f.read_bytes())
    return True


def claim(run_dir: str | Path, params: Mapping[str, Any],
          default: Callable[[str], Any] | None = None, fresh: bool = False) -> dict | None:
    """Make ``run_dir`` the folder of ``params`` (a trial's flattened params), before anything
    is computed, under :class:`RunLock`: ``fresh`` moves an earlier run's files aside
    (:func:`move_aside`); :func:`check_layout` refuses odd files; a recorded ``config.json``
    whose params, plus ``default(key)`` for keys added since, differ from ``params`` while
    the folder holds trial files is refused (:func:`refusal`). Returns the recorded params
    (None: none recorded; the caller checks the rows of such a folder, then
    :func:`write_config`)."""
    run_dir = Path(run_dir)
    if fresh:
        move_aside(run_dir)
    recorded = check_layout(run_dir)
    if recorded is None:
        return None
    want = trial_defining(params)
    had = with_defaults(recorded, want, default)
    key = same_params(had, want)
    if key is not None:
        if any((run_dir / TRIALS_DIR).glob("[0-9]*.json")):
            raise refusal(run_dir, key, had.get(key, ABSENT), want.get(key, ABSENT))
        log.info("%s holds no trials of its recorded config (%s=%s); recording this run's",
                 run_dir, key, _shown(had.get(key, ABSENT)))
    return recorded


def write_table(run_dir: str | Path, rows: Iterable[Mapping[str, Any]]) -> Path:
    """``trials.csv``: one row per trial, columns in first-seen order, sorted by trial."""
    df = pd.DataFrame(sorted(rows, key=lambda r: r[TRIAL]))
    path = Path(run_dir) / TABLE_FILE
    atomic_write_bytes(path, df.to_csv(index=False).encode())
    return path


def summarize(rows: list[Mapping[str, Any]], interval: Callable[[int, int], tuple]) -> dict:
    """Aggregate of a run's rows; ``interval(successes, n)`` gives the 95% interval (Wilson)."""
    n = len(rows)
    success = np.array([bool(r["success"]) for r in rows])
    col = lambda k: np.array([float(r[k]) for r in rows if r.get(k) is not None])  # noqa: E731

    def mean(k: str) -> float | None:   # None (JSON null) when no row has the value
        v = col(k)
        return float(np.mean(v)) if v.size and np.isfinite(v).all() else None

    low, high = interval(int(success.sum()), n)
    return {
        "n_trials": n,
        "successes": int(success.sum()),
        "success_rate": float(success.mean()),
        "success_ci95": [float(low), float(high)],
        "median_final_distance": float(np.median(col("final_distance"))),   # a row must have it
        "mean_final_distance": mean("final_distance"),
        "mean_deviation": mean("mean_deviation"),
        "mean_collisions": mean("n_collisions"),
        "memory_bits": mean("memory_bits"),
        "entropy_bound_bits": mean("entropy_bound_bits"),
        "memory_compressed_bits": (mean("memory_compressed_bits")
                                   if col("memory_compressed_bits").size else None),
        "weights_bits": mean("weights_bits"),
        "mean_time_per_step_s": mean("time_per_step_s"),
    }


def _num(x: Any, spec: str, scale: float = 1.0) -> str:
    return "n/a" if x is None else format(scale * x, spec)


def format_summary(summary: Mapping[str, Any], title: str) -> str:
    """The short table ``python -m mbnav.run`` prints at the end."""
    s = summary
    lo, hi = s["success_ci95"]
    lines = [
        title,
        f"  success rate           {s['successes']}/{s['n_trials']} = {s['success_rate']:.0%}"
        f"   (95% Wilson interval {lo:.0%} – {hi:.0%})",
        f"  median final distance  {_num(s['median_final_distance'], '.2f')} m",
        f"  mean deviation         {_num(s['mean_deviation'], '.2f')} m",
        f"  memory                 {_num(s['memory_bits'], ',.0f')} bits measured, "
        + (f"{_num(s['memory_compressed_bits'], ',.0f')} bits compressed "
           f"({s.get('params', {}).get('readout.codec', 'codec')}), "
           if s.get("memory_compressed_bits") is not None else "")
        + f"{_num(s['entropy_bound_bits'], ',.0f')} bits entropy bound",
        f"  mean time per step     {_num(s['mean_time_per_step_s'], '.2f', 1e3)} ms",
    ]
    if s.get("note"):
        lines.append(f"  note                   {s['note']}")
    return "\n".join(lines)
