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
flight. :class:`RunLock` (``fcntl.flock`` on ``<run>/.lock``) keeps two processes from working
on one folder at once: the second waits, then finds the trials done.
"""

from __future__ import annotations

import fcntl
import logging
import math
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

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
#: (readout.codec: compressed items give bit-identical novelties; frame only draws figures.)
NEUTRAL_KEYS = ("trials", "threads", "figures", "frame", "cache_dir", "readout.codec")
TRIAL = "trial"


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
    """None if ``a`` and ``b`` agree on every outcome-relevant key, else the first differing key."""
    for key in sorted(set(a) | set(b)):
        if key in NEUTRAL_KEYS:
            continue
        va, vb = a.get(key), b.get(key)
        if va != vb and not (_isnan(va) and _isnan(vb)):
            return key
    return None


def _isnan(x: Any) -> bool:
    return isinstance(x, float) and math.isnan(x)


#: Keys every trial row holds besides its parameters (a row without them is a corrupt file).
ROW_KEYS = (TRIAL, "success", "final_distance")


class TrialStore:
    """``<run>/trials/``: one ``NNNNNN.json`` + ``NNNNNN.npz`` pair per finished trial."""

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir) / "trials"
        self.dir.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(self.dir)      # left by a process killed mid-write

    def paths(self, i: int) -> tuple[Path, Path]:
        stem = self.dir / f"{i:06d}"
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
             indices: Iterable[int]) -> dict[int, dict]:
        """Rows of the trials in ``indices`` already done (an int n means 0..n-1). ValueError if
        one was run with other params."""
        rows = {}
        for i in (range(indices) if isinstance(indices, int) else indices):
            want = params_of(i)
            row = self.load(i, want)
            if row is None:
                continue
            key = same_params({k: row.get(k) for k in want}, want)
            if key is not None:
                raise ValueError(
                    f"hydra.run.dir={self.dir.parent} is invalid: it holds trial {i} run with "
                    f"{key}={row.get(key)!r}, not {want.get(key)!r}; "
                    "use another folder or delete it")
            rows[i] = row
        return rows

    def done_and_beyond(self, params_of: Callable[[int], Mapping[str, Any]], n: int
                        ) -> tuple[dict[int, dict], str | None]:
        """Done rows of trials 0..n-1, plus those finished beyond n by an earlier, longer run
        (they stay in the table; the note, also logged, says so)."""
        rows = self.done(params_of, [*range(n), *(i for i in self.on_disk() if i >= n)])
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
    """An exclusive advisory lock (``fcntl.flock``) on ``<run>/.lock`` for a ``with`` block.

    A second process on the same folder waits (saying so once on the log) until the first is
    done; the lock goes with the process, so a killed holder never leaves the folder locked."""

    def __init__(self, run_dir: str | Path) -> None:
        self.path = Path(run_dir) / ".lock"
        self.fd: int | None = None

    def __enter__(self) -> RunLock:
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            log.warning("%s is in use by another process; waiting for it to finish",
                        self.path.parent)
            fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


def write_table(run_dir: str | Path, rows: Iterable[Mapping[str, Any]]) -> Path:
    """``trials.csv``: one row per trial, columns in first-seen order, sorted by trial."""
    df = pd.DataFrame(sorted(rows, key=lambda r: r[TRIAL]))
    path = Path(run_dir) / "trials.csv"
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
