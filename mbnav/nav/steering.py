"""Steering policies, and the lateral law: turn toward the less novel (more familiar) side.

A steering policy turns the novelties of a control period into the turn rate ω (rad/s); the trial
loop (:func:`mbnav.nav.run_trial`) and the Gymnasium agent (:class:`mbnav.env.MushroomBodyAgent`)
ask it once per period, and readouts only learn and score. ``steering=`` picks one in the app
(``conf/steering/<name>.yaml``, keys = the constructor's arguments):

* :class:`LateralSteering` (``steering=lateral``, the default): the law below, gain ``alpha``;
* :class:`mbnav.nav.scanning.ScanSteering` (``steering=scan``): sample headings, turn to the best.

The :class:`Steering` protocol is what either provides: ``reset()`` before a trial's first
period, ``omega(k, d_left, d_right, sim, model, vision)`` for period ``k`` (``sim``, ``model``
and ``vision`` are there for a policy that looks around, as scanning does), and
``extra_renders``, the renders it made beyond one a period since ``reset``.

The lateral law:

    ω = α · (d_R − d_L) / (|d_L| + |d_R|),      ω = 0 when |d_L| + |d_R| = 0,

with ω counter-clockwise positive (ω > 0 turns left). If the left view is the more familiar one
(d_L < d_R) the robot turns left. The paper writes ω = α·(d_L − d_R)/(d_L + d_R) with a clockwise-
positive ω (its iGibson convention, and the authors' code writes the same law with familiarities
f = −d: ω ∝ (f_R − f_L)/(f_R + f_L) in the opposite sign convention); all three are the same law:
steer toward the lower novelty. |ω| <= α. Novelties are non-negative, except an opponent
readout's signed d_att − d_rep (:class:`mbnav.models.OpponentMBON`), hence the absolute values.

>>> steer(1.0, 3.0, alpha=1.0)   # left more familiar -> turn left (CCW, positive)
0.5
>>> steer(0.0, 0.0, alpha=1.0)
0.0
"""

from __future__ import annotations

import math
from typing import Any, Protocol, runtime_checkable

from mbnav.config import fail, fence


def _novelty(name: str, d) -> float:
    d = float(d)
    if not math.isfinite(d):
        raise fail(name, d, "a finite novelty (>= 0, or signed for an opponent readout)")
    return d


def steer(d_left: float, d_right: float, alpha: float) -> float:
    """ω (rad/s) from the two novelties; ValueError for a non-finite input."""
    d_left, d_right = _novelty("d_left", d_left), _novelty("d_right", d_right)
    alpha = fence("steering.alpha", alpha, "alpha")
    total = abs(d_left) + abs(d_right)
    if total == 0.0:
        return 0.0
    return alpha * (d_right - d_left) / total


def familiarity_signal(d_left: float, d_right: float) -> float:
    """The normalised lateral difference (d_L − d_R)/(d_L + d_R) in [−1, 1] (0 if both are 0).

    Positive means the right side is more familiar (the robot will turn right, clockwise).
    """
    total = float(d_left) + float(d_right)
    return 0.0 if total == 0.0 else (float(d_left) - float(d_right)) / total


@runtime_checkable
class Steering(Protocol):
    """A steering policy: see the module docstring."""

    extra_renders: int

    def reset(self) -> None: ...

    def omega(self, k: int, d_left: float, d_right: float, sim: Any, model: Any,
              vision: Any) -> float: ...


class LateralSteering:
    """ω = :func:`steer` (d_L, d_R, ``alpha``) every period; ``alpha = 0`` is the blind control.

    >>> LateralSteering(alpha=1.0).omega(0, 1.0, 3.0, None, None, None)
    0.5
    """

    extra_renders = 0     # it looks only at the period's own render

    def __init__(self, alpha: float = 3.97):
        self.alpha = fence("steering.alpha", alpha, "alpha")

    def reset(self) -> None:
        """Nothing to forget: the law has no state."""

    def omega(self, k: int, d_left: float, d_right: float, sim=None, model=None,
              vision=None) -> float:
        return steer(d_left, d_right, self.alpha)

    def __repr__(self) -> str:
        return f"LateralSteering(alpha={self.alpha})"
