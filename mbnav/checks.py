"""The project's one-line argument errors: ``<name>=<value> is invalid: must be <allowed>``.

Pure Python (no torch, no numpy), so every layer can use it.
"""

from __future__ import annotations

import math
import numbers


def fail(name: str, value, allowed: str) -> ValueError:
    """Build the project's one-line ValueError for ``name=value``."""
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return ValueError(f"{name}={text} is invalid: must be {allowed}")


def check_int(name: str, value, low: int, high: int | None = None) -> int:
    """Return ``value`` as int if it is an integer in [low, high]; raise otherwise."""
    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise fail(name, value, allowed)
    if value < low or (high is not None and value > high):
        raise fail(name, value, allowed)
    return int(value)


def check_real(name: str, value, low: float, high: float, *, low_open: bool = True,
               high_open: bool = True) -> float:
    """Return ``value`` as float if it lies in the interval; raise otherwise."""
    left, right = ("(" if low_open else "["), (")" if high_open else "]")
    allowed = f"a finite number in {left}{low}, {high}{right}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise fail(name, value, allowed)
    v = float(value)
    if not math.isfinite(v):
        raise fail(name, value, allowed)
    if (v <= low if low_open else v < low) or (v >= high if high_open else v > high):
        raise fail(name, value, allowed)
    return v
