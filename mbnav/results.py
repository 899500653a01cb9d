"""Result files of one run folder: atomic writes, per-trial files, resume, trials.csv, summary.

Layout (docs/architecture.md, "Result files")::

    <run>/trials/000007.npz   arrays of trial 7 (written first)
    <run>/trials/000007.json  its row: trial index, flattened parameters, scalars (written last)
    <run>/trials.csv          all rows;  <run>/summary.json  aggregate over the rows

Every file is written to a temporary name in the same folder and moved into place with
``os.replace``, which is atomic on POSIX: a reader (or a rerun after SIGKILL) sees either the
old file or the complete new one. A trial counts as done when its ``.json`` and ``.npz`` both
parse and its parameters equal the current run's; a rerun skips done trials and recomputes the
rest, so a killed run loses only the trials in flight.
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

#: Parameters that do not change a trial's outcome; a rerun may change them and still resume.
#: (readout.codec: compressed items give bit-identical novelties.)
NEUTRAL_KEYS = ("trials", "threads", "figures", "cache_dir", "readout.codec")
TRIAL = "trial"


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and ``os.replace``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=1, default=_jsonable) + "\n").encode())


def atomic_save_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    atomic_write_bytes(path, buf.getvalue())


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict → ``{"encoder.n_kc": 8000, ...}``; lists become JSON text (one CSV cell)."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(list(value), default=_jsonable)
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


class TrialStore:
    """``<run>/trials/``: one ``NNNNNN.json`` + ``NNNNNN.npz`` pair per finished trial."""

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir) / "trials"
        self.dir.mkdir(parents=True, exist_ok=True)
        for stale in self.dir.glob(".*.tmp"):   # left by a process killed mid-write
            stale.unlink(missing_ok=True)

    def paths(self, i: int) -> tuple[Path, Path]:
        stem = self.dir / f"{i:06d}"
        return stem.with_suffix(".json"), stem.with_suffix(".npz")

    def load(self, i: int) -> dict | None:
        """Row of trial ``i`` if both its files exist and parse, else None."""
        js, npz = self.paths(i)
        try:
            row = json.loads(js.read_text())
            with np.load(npz) as z:
                z.files  # noqa: B018  (reads the zip directory: fails on a truncated file)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            return None
        return row if isinstance(row, dict) and row.get(TRIAL) == i else None

    def done(self, params_of: Callable[[int], Mapping[str, Any]], n: int) -> dict[int, dict]:
        """Rows of trials ``0..n-1`` already done. ValueError if one was run with other params."""
        rows = {}
        for i in range(n):
            row = self.load(i)
            if row is None:
                continue
            key = same_params({k: row.get(k) for k in params_of(i)}, params_of(i))
            if key is not None:
                raise ValueError(
                    f"hydra.run.dir={self.dir.parent} is invalid: it holds trial {i} run with "
                    f"{key}={row.get(key)!r}, not {params_of(i).get(key)!r}; "
                    "use another folder or delete it")
            rows[i] = row
        return rows

    def write(self, i: int, row: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> None:
        """Arrays first, row last: the ``.json`` marks the trial done."""
        js, npz = self.paths(i)
        atomic_save_npz(npz, arrays)
        atomic_write_json(js, {TRIAL: i, **row})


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
    low, high = interval(int(success.sum()), n)
    return {
        "n_trials": n,
        "successes": int(success.sum()),
        "success_rate": float(success.mean()),
        "success_ci95": [float(low), float(high)],
        "median_final_distance": float(np.median(col("final_distance"))),
        "mean_final_distance": float(np.mean(col("final_distance"))),
        "mean_deviation": float(np.mean(col("mean_deviation"))),
        "mean_collisions": float(np.mean(col("n_collisions"))),
        "memory_bits": float(np.mean(col("memory_bits"))),
        "entropy_bound_bits": float(np.mean(col("entropy_bound_bits"))),
        "memory_compressed_bits": (float(np.mean(col("memory_compressed_bits")))
                                   if col("memory_compressed_bits").size else None),
        "weights_bits": float(np.mean(col("weights_bits"))),
        "mean_time_per_step_s": float(np.mean(col("time_per_step_s"))),
    }


def format_summary(summary: Mapping[str, Any], title: str) -> str:
    """The short table ``python -m mbnav.run`` prints at the end."""
    s = summary
    lo, hi = s["success_ci95"]
    lines = [
        title,
        f"  success rate           {s['successes']}/{s['n_trials']} = {s['success_rate']:.0%}"
        f"   (95% Wilson interval {lo:.0%} – {hi:.0%})",
        f"  median final distance  {s['median_final_distance']:.2f} m",
        f"  mean deviation         {s['mean_deviation']:.2f} m",
        f"  memory                 {s['memory_bits']:,.0f} bits measured, "
        + (f"{s['memory_compressed_bits']:,.0f} bits compressed "
           f"({s.get('params', {}).get('readout.codec', 'codec')}), "
           if s.get("memory_compressed_bits") is not None else "")
        + f"{s['entropy_bound_bits']:,.0f} bits entropy bound",
        f"  mean time per step     {1e3 * s['mean_time_per_step_s']:.2f} ms",
    ]
    return "\n".join(lines)
