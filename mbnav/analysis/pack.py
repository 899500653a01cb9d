"""Pack a sweep's results into a small folder that can ship with the repository.

A *packed results folder* holds what the notebooks and ``mbnav.analysis`` read, without the
per-trial files of the sweep:

* ``trials.csv.gz`` — every row and column of the sweep's joined ``trials.csv`` tables (what
  :func:`~mbnav.analysis.load_results` returns, before its model columns), ``run_dir`` holding
  the run folder's path relative to the sweep, plus ``final_x`` / ``final_y`` (the last sample of
  each trial's arrays, so Fig. 3B draws every trial);
* ``trajectories.npz`` — the arrays (t, x, y, theta, v, omega, d_left, d_right) of the first
  ``n_trajectories`` trials of each run: the ones Fig. 3A draws;
* ``world-<hash>.json`` and ``training-<hash>.npz`` — each distinct ``world.json`` and
  ``training.npz`` of the runs once (the route views feed the capacity section);
* ``pack.json`` — the index: format, source, and per run its world, training and summary;
* ``README.md`` — where the tables come from: command, date, commit, machine.

:func:`~mbnav.analysis.load_results` and the other readers of :mod:`mbnav.analysis.load` take a
packed folder wherever they take a sweep folder. Make one with::

    python -m mbnav.analysis.pack outputs/multirun/paper_fig3 docs/results/paper_fig3
"""

from __future__ import annotations

import argparse
import datetime as dt
import gzip
import hashlib
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from mbnav.config import fail
from mbnav.io import (
    atomic_save_npz,
    atomic_write_bytes,
    atomic_write_json,
    dumps,
    load_npz,
    loads,
)
from mbnav.run_folder import SUMMARY_FILE, TABLE_FILE, TRIALS_DIR, RunFolder

from .load import (
    PACK_FILE,
    PACK_FORMAT,
    PACK_TRAJECTORIES,
    PACK_TRIALS,
    RUN_COLUMN,
    TRIAL_COLUMN,
    find_run_dirs,
    is_packed,
    load_run,
    load_summary,
    trajectory_key,
)

FINAL_COLUMNS = ("final_x", "final_y")


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:12]


def _arrays_digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:12]


def _git(folder: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True,
                             timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def _commit(folder: Path) -> str:
    sha = _git(folder, "rev-parse", "HEAD")
    if not sha:
        return "unknown (not in a git checkout)"
    dirty = _git(folder, "status", "--porcelain", "--untracked-files=no")
    return sha + (" (with uncommitted changes)" if dirty else "")


def cpu_model() -> str:
    """``lscpu``'s "Model name" (else /proc/cpuinfo's "model name", else "unknown")."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def sweep_command(sweep: Path) -> str:
    """The ``python -m mbnav.run`` command of a Hydra multirun folder (its ``multirun.yaml``),
    else of a single run (``.hydra/overrides.yaml``); "unknown" without either."""
    from omegaconf import OmegaConf  # Hydra's config library: a dependency of mbnav.run

    for f, multirun in ((sweep / "multirun.yaml", True), (sweep / ".hydra" / "overrides.yaml",
                                                          False)):
        if not f.is_file():
            continue
        try:
            cfg = OmegaConf.to_container(OmegaConf.load(f), resolve=False)
            task = cfg["hydra"]["overrides"]["task"] if multirun else cfg
        except Exception:   # noqa: BLE001 - any unreadable file: the command is "unknown"
            continue
        if isinstance(task, list):
            return " ".join(["python -m mbnav.run", *(["-m"] if multirun else []),
                             *map(str, task)])
    return "unknown"


def _source_name(sweep: Path) -> str:
    """The sweep folder relative to its git checkout (e.g. ``outputs/multirun/paper_fig3``),
    else its name."""
    top = _git(sweep, "rev-parse", "--show-toplevel")
    try:
        return sweep.resolve().relative_to(Path(top).resolve()).as_posix() if top else sweep.name
    except ValueError:
        return sweep.name


def _relative(run: Path, sweep: Path) -> str:
    rel = run.resolve().relative_to(sweep.resolve()).as_posix()
    return rel or "."


def pack_results(sweep_dir: str | Path, out_dir: str | Path, n_trajectories: int = 10,
                 command: str | None = None, note: str = "",
                 trajectory_dtype: str = "float32") -> Path:
    """Pack the sweep (or run) folder ``sweep_dir`` into ``out_dir``; return ``out_dir``.

    ``n_trajectories``: trials per run whose arrays are kept (the first ones, which Fig. 3A
    draws; 0 keeps none). ``command``: the command that made the sweep, for the README
    (default: read from the sweep's ``multirun.yaml``). ``note``: a paragraph added to the
    README. ``trajectory_dtype``: "float32" (default: half the size; positions to about a
    micrometre) or "float64" (the arrays as the runs wrote them). ``final_x`` / ``final_y`` are
    always the float64 values. Files already in ``out_dir`` other than the pack's own are left
    alone (an earlier pack's worlds and trainings that this one no longer uses are removed);
    every file is written atomically, ``pack.json`` before the removals.
    """
    sweep = Path(sweep_dir)
    if isinstance(n_trajectories, bool) or not isinstance(n_trajectories, (int, np.integer)) \
            or n_trajectories < 0:
        raise fail("n_trajectories", n_trajectories, "an integer >= 0")
    if trajectory_dtype not in ("float32", "float64"):
        raise fail("trajectory_dtype", trajectory_dtype, "'float32' or 'float64'")
    if not sweep.is_dir():
        raise fail("sweep_dir", str(sweep), "an existing results folder written by mbnav.run")
    if is_packed(sweep):
        raise fail("sweep_dir", str(sweep), "a sweep folder, not a packed one")
    runs = find_run_dirs(sweep)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    frames, index, trajectories, written, all_finals = [], [], {}, set(), []
    for run in runs:
        df = load_run(run)
        if not len(df):
            continue
        name = _relative(run, sweep)
        folder = RunFolder(run)
        finals = []
        for i, trial in enumerate(df[TRIAL_COLUMN].astype(int)):
            f = folder.trial_paths(trial)[1]
            a = load_npz(f) if f.is_file() else {}
            finals.append((float(a["x"][-1]), float(a["y"][-1])) if "x" in a else (np.nan,) * 2)
            if i < n_trajectories and a:
                trajectories.update({
                    trajectory_key(len(index), trial, k):
                        v.astype(trajectory_dtype) if v.dtype.kind == "f" else v
                    for k, v in a.items()})
        all_finals += finals
        df[RUN_COLUMN] = name
        frames.append(df)
        entry = {"name": name, "summary": load_summary(run),
                 "trajectories": [int(t) for t in df[TRIAL_COLUMN].head(n_trajectories)
                                  if folder.trial_paths(int(t))[1].is_file()]}
        world = folder.world
        if world.is_file():
            data = world.read_bytes()
            entry["world"] = f"world-{_digest(data)}.json"
            if entry["world"] not in written:
                atomic_write_bytes(out / entry["world"], data)
                written.add(entry["world"])
        training = folder.training
        if training.is_file():
            arrays = load_npz(training)
            entry["training"] = f"training-{_arrays_digest(arrays)}.npz"
            if entry["training"] not in written:
                atomic_save_npz(out / entry["training"], arrays)
                written.add(entry["training"])
        index.append(entry)
    if not frames:
        raise fail("sweep_dir", str(sweep),
                   f"a folder with {TABLE_FILE} or {TRIALS_DIR}/*.json below it")
    table = pd.concat(frames, ignore_index=True, sort=False)
    for col, values in zip(FINAL_COLUMNS, zip(*all_finals, strict=True), strict=True):
        if col not in table.columns:      # after the runs' own columns, in load_results' order
            table[col] = values
    buf = io.BytesIO()
    with gzip.GzipFile(fileobj=buf, mode="wb", mtime=0) as gz:
        gz.write(table.to_csv(index=False).encode())
    atomic_write_bytes(out / PACK_TRIALS, buf.getvalue())
    atomic_save_npz(out / PACK_TRAJECTORIES, trajectories)
    newest = max(f.stat().st_mtime for r in runs for f in RunFolder(r).result_files())
    made = dt.datetime.fromtimestamp(newest, dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    provenance = {"command": command or sweep_command(sweep), "finished": made,
                  "commit": _commit(sweep), "machine": cpu_model(),
                  "packed": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                  "source": _source_name(sweep)}
    _write_readme(out, provenance, table, index, n_trajectories, trajectory_dtype, note)
    atomic_write_json(out / PACK_FILE, {"format": PACK_FORMAT, "provenance": provenance,
                                        "n_trajectories": int(n_trajectories),
                                        "trajectory_dtype": trajectory_dtype, "runs": index})
    for stale in [*out.glob("world-*.json"), *out.glob("training-*.npz")]:
        if stale.name not in written:   # of an earlier pack into this folder
            stale.unlink()
    return out


def _write_readme(out: Path, prov: dict, table: pd.DataFrame, index: list[dict],
                  n_trajectories: int, dtype: str, note: str) -> None:
    trials = {e["name"]: int((table[RUN_COLUMN] == e["name"]).sum()) for e in index}
    counts = sorted(set(trials.values()))
    per_run = f"{counts[0]}–{counts[-1]}" if len(counts) > 1 else str(counts[0])
    try:
        shown = out.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        shown = out.as_posix()
    text = f"""# Packed results: {out.name}

The trial table of a sweep of `mbnav.run`, packed with
`python -m mbnav.analysis.pack {prov["source"]} {shown}` so that the notebooks open on it.
`mbnav.analysis.load_results("{shown}")` reads it as it reads the sweep folder.

| | |
|---|---|
| sweep command | `{prov["command"]}` |
| last trial written | {prov["finished"]} |
| commit | `{prov["commit"]}` |
| machine (`lscpu` model name) | {prov["machine"]} |
| packed | {prov["packed"]} |

* `{PACK_TRIALS}`: {len(table)} trials of {len(index)} runs ({per_run} per run), every column of
  their `{TABLE_FILE}`; `run_dir` is the run's folder relative to the sweep; `final_x`, `final_y`
  are the last sample of each trial's arrays.
* `{PACK_TRAJECTORIES}`: the arrays of the first {n_trajectories} trials of each run (the ones
  Fig. 3A draws), as {dtype}.
* `world-*.json`, `training-*.npz`: the runs' world and training drive (route views), each
  distinct file once; `{PACK_FILE}` says which run uses which, with each run's `{SUMMARY_FILE}`.
"""
    if note:
        text += "\n" + note.strip() + "\n"
    atomic_write_bytes(out / "README.md", text.encode())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m mbnav.analysis.pack",
        description="Pack a sweep's trial tables, a few trajectories, worlds and route views "
                    "into a small folder that mbnav.analysis.load_results reads.")
    ap.add_argument("sweep", metavar="SWEEP", help="a multirun (or run) folder of mbnav.run")
    ap.add_argument("out", metavar="OUT", help="the packed folder to write")
    ap.add_argument("--trajectories", type=int, default=10, metavar="N",
                    help="trials per run whose arrays are kept (default 10)")
    ap.add_argument("--float64", action="store_true",
                    help="keep the trajectories as float64 (default float32, half the size)")
    ap.add_argument("--command", default=None,
                    help="the command that made the sweep (default: from multirun.yaml)")
    ap.add_argument("--note", default="", help="a paragraph for the README")
    a = ap.parse_args(argv)
    try:
        out = pack_results(a.sweep, a.out, n_trajectories=a.trajectories, command=a.command,
                           note=a.note, trajectory_dtype="float64" if a.float64 else "float32")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    index = loads((out / PACK_FILE).read_text())
    names = {PACK_FILE, PACK_TRIALS, PACK_TRAJECTORIES, "README.md",
             *(e[k] for e in index["runs"] for k in ("world", "training") if k in e)}
    size = sum((out / n).stat().st_size for n in names)
    print(dumps({"out": str(out), "bytes": size}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
