"""Structured-config schemas for ``conf/`` and the value checks Hydra's types cannot express.

Each dataclass is registered in Hydra's ConfigStore and named in the defaults list of the YAML
file it types (``conf/config.yaml`` starts with ``- schema``, ``conf/encoder/flyhash.yaml`` with
``- /schema_encoder_flyhash@_here_``, ...). Hydra then rejects a value of the wrong type while
composing, e.g. ``encoder.n_kc=abc``. Model parts keep ``_target_`` plus exactly their
constructor's arguments; ``???`` (MISSING) marks sizes known only at run time (``n_pn``,
``seed``, the MBON's ``n_kc``), which :func:`mbnav.run.build_model` fills in before
``hydra.utils.instantiate``.

:func:`validate` checks ranges (κ ∈ (0, 1), n_kc ≥ 1, trials ≥ 1, ...) and raises
``ValueError("<key>=<value> is invalid: must be <allowed>")`` with the key as the user types it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf


# --- model parts (group options) --------------------------------------------------------------
@dataclass
class FlyHashConfig:
    _target_: str = "mbnav.models.FlyHash"
    n_pn: int = MISSING
    n_kc: int = 8000
    kappa: float = 0.1
    fan_in: float = 10.0
    seed: int = MISSING


@dataclass
class LSHConfig:
    _target_: str = "mbnav.models.LSH"
    n_pn: int = MISSING
    n_kc: int = 8000
    seed: int = MISSING


@dataclass
class PerfectMemoryConfig:
    _target_: str = "mbnav.models.PerfectMemory"
    n_pn: int = MISSING


@dataclass
class StoredMemoryConfig:
    _target_: str = "mbnav.models.StoredMemory"
    metric: str = "auto"


@dataclass
class MBONConfig:
    _target_: str = "mbnav.models.MBON"
    n_kc: int = MISSING
    learning_rate: float = 1.0


@dataclass
class WorldConfig:
    name: str = "apartment"
    seed: int = 0


@dataclass
class RouteConfig:
    name: str = "paper"


# --- plain sections (keys = constructor / function arguments) ---------------------------------
@dataclass
class RobotConfig:
    wheel_radius: float = 0.0613
    axle_track: float = 0.372
    base_radius: float = 0.28


@dataclass
class CameraConfig:
    render_size: int = 48  # TinyRenderer's cost grows with the pixel count
    fov_deg: float = 90.0
    camera_height: float = 0.6


@dataclass
class PhysicsConfig:
    physics_dt: float = 1 / 120
    control_dt: float = 0.1


@dataclass
class VisionConfig:
    size: int = 33
    blur: int = 7
    field_width: int = 22
    left: int = 0
    middle: int = 5
    right: int = 11


@dataclass
class SteeringConfig:
    alpha: float = 1.0


@dataclass
class TrialConfig:
    v_train: float | None = None
    v_test: float | None = None
    duration: float | None = None
    success_radius: float = 2.0
    snapshot_interval: float = 0.5


@dataclass
class NoiseConfig:
    start_pose: float = 0.05
    start_heading: float = 0.035
    motor: float = 0.02
    image: float = 0.0


@dataclass
class Config:
    """The whole experiment; ``encoder`` and ``readout`` are typed by their options' schemas."""

    encoder: Any = MISSING
    readout: Any = MISSING
    world: WorldConfig = field(default_factory=WorldConfig)
    route: RouteConfig = field(default_factory=RouteConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)
    trial: TrialConfig = field(default_factory=TrialConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    seed: int = 0
    trials: int = 20
    threads: int = 1
    figures: bool = True
    cache_dir: str | None = None


def register() -> None:
    """Store every schema in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="schema", node=Config)
    for group, name, node in (
        ("encoder", "flyhash", FlyHashConfig),
        ("encoder", "lsh", LSHConfig),
        ("encoder", "perfect", PerfectMemoryConfig),
        ("readout", "memory", StoredMemoryConfig),
        ("readout", "mbon", MBONConfig),
        ("world", "world", WorldConfig),
        ("route", "route", RouteConfig),
    ):  # top-level names, so that they are neither choices of <group> nor groups in --help
        cs.store(name=f"schema_{group}_{name}", node=node)


register()


# --- range checks -----------------------------------------------------------------------------
def _bad(key: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"{key}={value} is invalid: must be {allowed}")


def _check(cfg: DictConfig, key: str, ok, allowed: str) -> None:
    value = OmegaConf.select(cfg, key, default=None, throw_on_missing=False)
    if value is None or value == "???":
        return
    if not ok(value):
        raise _bad(key, value, allowed)


_RULES = (
    ("trials", lambda v: v >= 1, ">= 1"),
    ("seed", lambda v: v >= 0, ">= 0"),
    ("threads", lambda v: v >= 1, ">= 1"),
    ("world.seed", lambda v: v >= 0, ">= 0"),
    ("encoder.n_kc", lambda v: v >= 1, ">= 1"),
    ("encoder.kappa", lambda v: 0 < v < 1, "in (0, 1)"),
    ("encoder.fan_in", lambda v: v > 0, "> 0"),
    ("readout.learning_rate", lambda v: 0 < v <= 1, "in (0, 1]"),
    ("steering.alpha", lambda v: v >= 0, ">= 0 (0 is the blind control)"),
    ("trial.v_train", lambda v: v > 0, "> 0 (m/s), or null for the route's own speed"),
    ("trial.v_test", lambda v: v > 0, "> 0 (m/s), or null for 0.4 * trial.v_train"),
    ("trial.duration", lambda v: v > 0, "> 0 (s), or null for the route's length at v_test"),
    ("trial.success_radius", lambda v: v > 0, "> 0 (m)"),
    ("trial.snapshot_interval", lambda v: v > 0, "> 0 (s)"),
    ("noise.start_pose", lambda v: v >= 0, ">= 0 (m)"),
    ("noise.start_heading", lambda v: v >= 0, ">= 0 (rad)"),
    ("noise.motor", lambda v: v >= 0, ">= 0 (rad/s)"),
    ("noise.image", lambda v: v >= 0, ">= 0 (grey levels)"),
    ("camera.render_size", lambda v: v >= 1, ">= 1"),
    ("physics.control_dt", lambda v: v > 0, "> 0 (s)"),
    ("physics.physics_dt", lambda v: v > 0, "> 0 (s)"),
)


def validate(cfg: DictConfig) -> None:
    """Raise ValueError naming key, value and allowed range for the first bad value in ``cfg``."""
    for key, ok, allowed in _RULES:
        _check(cfg, key, ok, allowed)
    if cfg.physics.physics_dt > cfg.physics.control_dt:
        raise _bad("physics.physics_dt", cfg.physics.physics_dt,
                   f"<= physics.control_dt={cfg.physics.control_dt}")


# --- folder names -----------------------------------------------------------------------------
def dirname(name: object, fallback: str = "default") -> str:
    """A folder name from Hydra's ``override_dirname`` or a choice: ``fallback`` when empty."""
    text = "" if name is None else str(name)
    return text.replace("/", "_") if text not in ("", "None") else fallback


def rundir(experiment: object, overrides: object) -> str:
    """Run folder name: ``experiment=<name>,`` (if one is chosen) + Hydra's ``override_dirname``
    (which leaves ``experiment`` out, so that sweep subfolders do not repeat it)."""
    parts = [f"experiment={experiment}" if dirname(experiment, "") else "", dirname(overrides, "")]
    return dirname(",".join(p for p in parts if p))


for _name, _fn in (("mbnav.dirname", dirname), ("mbnav.rundir", rundir)):
    if not OmegaConf.has_resolver(_name):
        OmegaConf.register_new_resolver(_name, _fn)
