"""A run's parameters and aggregate: flattening, comparing, the refusal line, the summary.

A trial's row holds its flattened parameters (:func:`flatten`); a folder resumes when its
recorded parameters equal the request's (:func:`same_params`, :data:`NEUTRAL_KEYS` aside;
:func:`with_defaults` gives keys added since today's defaults), and is refused in one line
otherwise (:func:`refusal`). :func:`summarize` aggregates the rows into ``summary.json``;
:func:`format_summary` is the table ``python -m mbnav.run`` prints. The files themselves, their
names and formats belong to :mod:`mbnav.run_folder`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mbnav.config import invalid
from mbnav.io import dumps

#: Parameters that do not change a trial's outcome; a rerun may change them and still resume.
#: (readout.codec: compressed items give bit-identical novelties; frame only draws figures;
#: fresh only says whether to move an earlier config's files aside.)
NEUTRAL_KEYS = ("trials", "threads", "figures", "frame", "cache_dir", "readout.codec", "fresh")
TRIAL = "trial"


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


#: A scanning MBON as recorded before steering became its own config group: the readout
#: ``mbnav.models.ScanningMBON`` with ``readout.every`` / ``arc_deg`` / ``samples`` (and the
#: unused lateral gain ``steering.alpha``); today an MBON with ``steering=scan``.
LEGACY_SCAN_TARGET, MBON_TARGET = "mbnav.models.ScanningMBON", "mbnav.models.MBON"
SCAN_TARGET = "mbnav.nav.ScanSteering"
LEGACY_SCAN = {"readout.every": "steering.every", "readout.arc_deg": "steering.arc_deg",
               "readout.samples": "steering.samples"}


#: LSH's ``encoder.exact_signs`` defaulted to false before it defaulted to true: an LSH record
#: without the key was run with the float32 product's signs.
LSH_TARGET, LSH_SIGNS = "mbnav.models.LSH", "encoder.exact_signs"


def upgraded(params: Mapping[str, Any]) -> dict[str, Any]:
    """Recorded ``params`` (a trial's row or a folder's config.json) in today's keys: an old
    scanning MBON becomes ``readout._target_=mbnav.models.MBON`` with ``steering.*``; an LSH
    record made before ``encoder.exact_signs`` existed gets ``encoder.exact_signs=false`` (what
    it ran with, not today's default); any other record is returned as it is (a copy). Its
    trials are the same trials (the steering refactor changed no trial), so such a folder
    resumes."""
    out = dict(params)
    if out.get("encoder._target_") == LSH_TARGET and LSH_SIGNS not in out:
        out[LSH_SIGNS] = False
    if out.get("readout._target_") != LEGACY_SCAN_TARGET:
        return out
    out["readout._target_"] = MBON_TARGET
    out.pop("steering.alpha", None)
    out["steering._target_"] = SCAN_TARGET
    for was, now in LEGACY_SCAN.items():
        if was in out:
            out[now] = out.pop(was)
    return out


def with_defaults(recorded: Mapping[str, Any], want: Iterable[str],
                  default: Callable[[str], Any] | None) -> dict[str, Any]:
    """``recorded`` plus, for each key of ``want`` it lacks, ``default(key)`` (a key added to
    the config after it was recorded; :data:`ABSENT` where no default is known)."""
    out = dict(recorded)
    for key in want:
        if key not in out:
            out[key] = ABSENT if default is None else default(key)
    return out


def shown(value: Any) -> str:
    """A value as typed in an override: true, null, 0.5, mbnav.models.MBON."""
    if value is ABSENT:
        return repr(value)
    if isinstance(value, bool) or value is None:
        return dumps(value)
    return str(value)


def refusal(run_dir: str | Path, key: str, old: Any, new: Any) -> ValueError:
    """The one-line ValueError of a folder that holds another config's trials."""
    return invalid("hydra.run.dir", run_dir, f"it holds trials run with {key}={shown(old)}, "
                   f"not {shown(new)}; rerun with fresh=true to move them aside, or use another "
                   "folder", as_typed=True)


def _isnan(x: Any) -> bool:
    return isinstance(x, float) and math.isnan(x)


#: Keys every trial row holds besides its parameters (a row without them is a corrupt file).
ROW_KEYS = (TRIAL, "success", "final_distance")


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
