"""The project's one-line argument errors and the fence of every user-facing setting.

Every error reads ``<name>=<value> is invalid: must be <allowed>`` and is raised through
:func:`fail`. :data:`FENCE` holds the type and range of every numeric config key, keyed as the
user types it (``trial.v_test``); adding a key's fence is one line there. The same table serves
``python -m mbnav.run`` (via :func:`mbnav.config.validate`), ``python -m mbnav.fitness`` and the
Python API (``Noise``, ``steer``, ``Simulation`` and its camera, ``Simulation.reset``, ``Vision``,
``train``, the textured apartment's knobs), which pass their own spelling of the name
(``--v-test``, ``alpha``, ``fov_deg``) and so never write a range of their own.

Pure Python (no torch, no numpy), so every layer can use it.

>>> fence("trial.success_radius", 2)
2.0
>>> fence("trial.success_radius", float("inf"), "--success-radius")
Traceback (most recent call last):
ValueError: --success-radius=inf is invalid: must be a finite number in (0, 10] (m)
>>> check_kappa(0.999, 500)  # doctest: +ELLIPSIS
Traceback (most recent call last):
ValueError: kappa=0.999 is invalid: must be such that ... at n_kc=500, kappa in (0.001, 0.999)
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass


def invalid(name: str, value, reason: str, *, as_typed: bool = False) -> ValueError:
    """The project's one-line ValueError ``<name>=<value> is invalid: <reason>``: the one helper
    every error goes through. ``as_typed`` shows ``value`` as typed (``str``), else its ``repr``
    (cut to 80 characters)."""
    text = str(value) if as_typed else repr(value)
    if len(text) > 80 and not as_typed:
        text = text[:77] + "..."
    return ValueError(f"{name}={text} is invalid: {reason}".splitlines()[0])


def fail(name: str, value, allowed: str, *, as_typed: bool = False) -> ValueError:
    """``invalid(name, value, "must be " + allowed)``."""
    return invalid(name, value, f"must be {allowed}", as_typed=as_typed)


def _fmt(x: float) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


@dataclass(frozen=True)
class Rule:
    """A number in [low, high] (ends open where marked); ``integer`` demands an int; ``none``
    (if set) says what null means, and allows it."""

    low: float
    high: float
    integer: bool = False
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    none: str | None = None

    def allowed(self, name: str = ".") -> str:
        """What is allowed, as words; "or null" only for config keys (``name`` with a dot)."""
        left, right = ("(" if self.low_open else "["), (")" if self.high_open else "]")
        kind = "an integer" if self.integer else "a finite number"
        text = f"{kind} in {left}{_fmt(self.low)}, {_fmt(self.high)}{right}"
        text += f" ({self.unit})" if self.unit else ""
        return text + (f", or null for {self.none}" if self.none and "." in name else "")

    def check(self, name: str, value):
        if value is None and self.none is not None:
            return None
        integral = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        if not (integral or (not self.integer and isinstance(value, numbers.Real)
                             and not isinstance(value, bool))):
            raise fail(name, value, self.allowed(name))
        v = int(value) if self.integer else float(value)
        if not math.isfinite(v):
            raise fail(name, value, self.allowed(name))
        if (v <= self.low if self.low_open else v < self.low) or \
                (v >= self.high if self.high_open else v > self.high):
            raise fail(name, value, self.allowed(name))
        return v


def Int(low: int, high: int, unit: str = "", none: str | None = None) -> Rule:  # noqa: N802
    return Rule(low, high, integer=True, unit=unit, none=none)


def Pos(high: float, unit: str = "", none: str | None = None) -> Rule:  # noqa: N802
    """A finite number in (0, high]."""
    return Rule(0.0, high, low_open=True, unit=unit, none=none)


def NonNeg(high: float, unit: str = "") -> Rule:  # noqa: N802
    """A finite number in [0, high]."""
    return Rule(0.0, high, unit=unit)


SEED_MAX = 2**32 - 1
#: Type and range of every numeric config key (relations between keys: mbnav.config.validate).
FENCE: dict[str, Rule] = {
    "seed": Int(0, SEED_MAX),
    "trials": Int(1, 100_000),
    "threads": Int(1, 1024),
    "world.seed": Int(0, SEED_MAX),
    "route.seed": Int(0, SEED_MAX, none="a named route (route=random draws its route from it)"),
    "world.texture_contrast": Rule(0.0, 3.0, none="the world's default (flat worlds: null)"),
    "world.texel_size": Rule(0.005, 0.2, unit="m", none="the world's default"),
    "world.n_tussocks": Int(1, 2000, "clumps", none="the world's default (others: null)"),
    "world.density": Rule(0.0, 5.0, unit="clumps per m² along the trails",
                          none="the world's default (others: null)"),
    "world.skyline_radius": Rule(10.5, 14.0, low_open=True, unit="m",
                                 none="the world's default (others: null)"),
    "encoder.n_kc": Int(1, 2**31 - 1),       # and the memory estimate (mbnav.config.validation)
    "encoder.kappa": Rule(0.0, 1.0, low_open=True, high_open=True),
    "encoder.fan_in": Rule(1.0, 100_000.0),
    "readout.learning_rate": Pos(1.0),
    "readout.weight_bits": Int(1, 16, "bits", none="binary weights at learning_rate 1"),
    "readout.turn_deg": Rule(0.0, 180.0, low_open=True, high_open=True,
                             unit="degrees"),                           # readout=mbon_opponent
    "readout.repulsive_learning_rate": Pos(1.0, none="readout.learning_rate"),
    "readout.n_hidden": Int(1, 100_000, "hidden units", none="readout.n_kc"),  # readout=infomax
    "readout.passes": Int(1, 1000, "passes over each training view"),
    "robot.wheel_radius": Pos(0.5, "m"),
    "robot.axle_track": Pos(2.0, "m"),
    "robot.base_radius": Pos(1.0, "m"),
    "camera.render_size": Int(33, 512, "pixels"),
    "camera.fov_deg": Rule(0.0, 180.0, low_open=True, high_open=True, unit="degrees"),
    "camera.camera_height": Pos(3.0, "m"),
    "physics.physics_dt": Pos(1.0, "s"),
    "physics.control_dt": Pos(1.0, "s"),
    "vision.size": Int(1, 512, "pixels"),
    "vision.blur": Int(1, 99, "pixels"),
    "vision.field_width": Int(1, 512, "columns"),
    "vision.left": Int(0, 511, "column"),
    "vision.middle": Int(0, 511, "column"),
    "vision.right": Int(0, 511, "column"),
    "steering.alpha": NonNeg(100.0, "rad/s; 0 is the blind control"),
    "steering.every": Int(1, 1000, "control periods between scans"),    # steering=scan
    "steering.arc_deg": Rule(0.0, 180.0, low_open=True, high_open=True, unit="degrees"),
    "steering.samples": Int(1, 64, "headings rendered per scan"),       # each one a render
    "trial.v_train": Pos(2.0, "m/s", none="the route's own speed"),
    "trial.v_test": Pos(2.0, "m/s", none="0.4 * trial.v_train"),
    "trial.duration": Pos(3600.0, "s", none="the route's length at v_test"),
    "trial.success_radius": Pos(10.0, "m"),
    "trial.snapshot_interval": Pos(60.0, "s"),
    "noise.start_pose": NonNeg(1.0, "m"),
    "noise.start_heading": NonNeg(math.pi, "rad"),
    "noise.motor": NonNeg(10.0, "rad/s"),
    "noise.image": NonNeg(255.0, "grey levels"),
    "noise.wheel": NonNeg(20.0, "rad/s, sd added to each wheel's speed per period"),
    "noise.wheel_gain": NonNeg(1.0, "sd of each wheel's speed factor 1 + N(0, sd) per period"),
    "noise.wheel_bias": Rule(-1.0, 1.0, unit="left wheel x (1 - b/2), right x (1 + b/2)"),
    "noise.light_angle": Rule(-180.0, 180.0, unit="degrees the light turns about z at test"),
    "noise.ambient": Rule(-0.85, 1.15, unit="added to the ambient coefficient 0.85 at test"),
    "noise.camera_height": Rule(-3.0, 3.0, unit="m added to camera.camera_height at test"),
    "noise.pn": NonNeg(255.0, "grey levels, sd added to each PN of a test view"),
    "noise.kc_swap": NonNeg(1.0, "fraction of a test code's active KCs swapped"),
    "familiarity_poses": Int(0, 1000),         # mbnav.fitness only
}


#: The allowed values of the string config keys that no constructor checks.
CHOICES: dict[str, tuple[str, ...]] = {
    "frame": ("world", "paper"),          # figures: world (x, y) or the paper's (y, -x)
}


def fence(key: str, value, name: str | None = None):
    """``value`` checked against ``FENCE[key]`` (int or float); the error names ``name or key``."""
    return FENCE[key].check(name or key, value)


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
    return Rule(low, high, low_open=low_open, high_open=high_open).check(name, value)


def check_finite(name: str, value) -> float:
    """Return ``value`` as float if it is a finite real number; raise otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(float(value)):
        raise fail(name, value, "a finite number")
    return float(value)


def check_kappa(kappa, n_kc: int, name: str = "kappa", n_kc_name: str = "n_kc"
                ) -> tuple[float, int]:
    """Check κ ∈ (0, 1) and that k = round(κ·n_kc) leaves at least one KC active and one
    inactive (1 <= k <= n_kc - 1; k = n_kc makes every code all ones); return (κ, k)."""
    kappa = check_real(name, kappa, 0.0, 1.0)
    k = round(kappa * n_kc)
    if not 1 <= k <= n_kc - 1:
        span = (f"kappa in ({_fmt(0.5 / n_kc)}, {_fmt((n_kc - 0.5) / n_kc)})" if n_kc >= 2
                else f"{n_kc_name} >= 2 (no kappa works at {n_kc_name}={n_kc})")
        raise fail(name, kappa, f"such that 1 <= k = round(kappa*n_kc) <= n_kc - 1 (one KC "
                   f"inactive at least): at {n_kc_name}={n_kc}, {span}")
    return kappa, k
