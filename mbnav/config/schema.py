"""Structured-config schemas for ``conf/`` and the value checks Hydra's types cannot express.

Each dataclass is registered in Hydra's ConfigStore and named in the defaults list of the YAML
file it types (``conf/config.yaml`` starts with ``- schema``, ``conf/encoder/flyhash.yaml`` with
``- /schema_encoder_flyhash@_here_``, ...). Hydra then rejects a value of the wrong type while
composing, e.g. ``encoder.n_kc=abc``. Model parts keep ``_target_`` plus exactly their
constructor's arguments; ``???`` (MISSING) in a YAML marks sizes known only at run time
(``n_pn``, ``seed``, the MBON's ``n_kc``), which :func:`mbnav.experiment.build_model` fills
in before
``hydra.utils.instantiate``.

One source per default: the dataclasses hold only types (every field ``MISSING``); the values
live in the YAML files. :func:`validate` (:mod:`mbnav.config.validation`) checks ranges,
relations between keys, unknown keys and model sizes, and raises
``ValueError("<key>=<value> is invalid: must be <allowed>")`` with the key as the user types it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf


# --- model parts (group options) --------------------------------------------------------------
@dataclass
class FlyHashConfig:
    _target_: str = "mbnav.models.FlyHash"
    n_pn: int = MISSING
    n_kc: int = MISSING
    kappa: float = MISSING
    fan_in: float = MISSING
    seed: int = MISSING


@dataclass
class LSHConfig:
    _target_: str = "mbnav.models.LSH"
    n_pn: int = MISSING
    n_kc: int = MISSING
    seed: int = MISSING
    exact_signs: bool = MISSING


@dataclass
class PerfectMemoryConfig:
    _target_: str = "mbnav.models.PerfectMemory"
    n_pn: int = MISSING


@dataclass
class StoredMemoryConfig:
    _target_: str = "mbnav.models.StoredMemory"
    metric: str = MISSING
    codec: str = MISSING


@dataclass
class MBONConfig:
    _target_: str = "mbnav.models.MBON"
    n_kc: int = MISSING
    learning_rate: float = MISSING
    weight_bits: int | None = MISSING


@dataclass
class InfoMaxConfig:
    _target_: str = "mbnav.models.InfoMax"
    n_kc: int = MISSING
    seed: int = MISSING
    n_hidden: int | None = MISSING
    learning_rate: float = MISSING
    passes: int = MISSING


@dataclass
class WorldConfig:
    name: str = MISSING
    seed: int = MISSING
    texture_contrast: float | None = MISSING  # textured worlds only; null: flat or the default
    texel_size: float | None = MISSING
    n_tussocks: int | None = MISSING      # world=tussocks only; null: not this world's knob
    density: float | None = MISSING
    skyline_radius: float | None = MISSING


@dataclass
class RouteConfig:
    name: str = MISSING
    train_name: str | None = MISSING  # route whose views are learned; None: ``name`` (run.py)
    seed: int | None = MISSING    # route=random: the seed its route is drawn from; else null
    length: Any = MISSING         # route=random: m, a number or [min, max]; null: the world's


# --- plain sections (keys = constructor / function arguments) ---------------------------------
@dataclass
class RobotConfig:
    wheel_radius: float = MISSING
    axle_track: float = MISSING
    base_radius: float = MISSING


@dataclass
class CameraConfig:
    render_size: int = MISSING
    fov_deg: float = MISSING
    camera_height: float = MISSING


@dataclass
class PhysicsConfig:
    physics_dt: float = MISSING
    control_dt: float = MISSING


@dataclass
class VisionConfig:
    size: int = MISSING
    blur: int = MISSING
    field_width: int = MISSING
    left: int = MISSING
    middle: int = MISSING
    right: int = MISSING
    interpolation: str = MISSING


@dataclass
class LateralSteeringConfig:
    _target_: str = "mbnav.nav.LateralSteering"
    alpha: float = MISSING


@dataclass
class ScanSteeringConfig:
    _target_: str = "mbnav.nav.ScanSteering"
    every: int = MISSING
    arc_deg: float = MISSING
    samples: int = MISSING


@dataclass
class TrialConfig:
    v_train: float | None = MISSING
    v_test: float | None = MISSING
    duration: float | None = MISSING
    success_radius: float = MISSING
    snapshot_interval: float = MISSING


@dataclass
class NoiseConfig:
    start_pose: float = MISSING
    start_heading: float = MISSING
    motor: float = MISSING
    image: float = MISSING
    wheel: float = MISSING
    wheel_gain: float = MISSING
    wheel_bias: float = MISSING
    light_angle: float = MISSING
    ambient: float = MISSING
    camera_height: float = MISSING
    pn: float = MISSING
    kc_swap: float = MISSING


@dataclass
class Config:
    """The whole experiment; ``encoder``, ``readout`` and ``steering`` are typed by their
    options' schemas."""

    encoder: Any = MISSING
    readout: Any = MISSING
    world: WorldConfig = field(default_factory=WorldConfig)
    route: RouteConfig = field(default_factory=RouteConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    steering: Any = MISSING           # typed by its option's schema (steering=lateral | scan)
    trial: TrialConfig = field(default_factory=TrialConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    seed: int = MISSING
    trials: int = MISSING
    threads: int = MISSING
    figures: bool = MISSING
    frame: str = MISSING
    cache_dir: str | None = MISSING
    fresh: bool = MISSING


#: (group, name, schema) of every group option: one line per option.
OPTIONS = (
    ("encoder", "flyhash", FlyHashConfig),
    ("encoder", "lsh", LSHConfig),
    ("encoder", "perfect", PerfectMemoryConfig),
    ("readout", "memory", StoredMemoryConfig),
    ("readout", "mbon", MBONConfig),
    ("readout", "infomax", InfoMaxConfig),
    ("steering", "lateral", LateralSteeringConfig),
    ("steering", "scan", ScanSteeringConfig),
    ("world", "world", WorldConfig),
    ("route", "route", RouteConfig),
)


def register() -> None:
    """Store every schema in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="schema", node=Config)
    for group, name, node in OPTIONS:
        # top-level names, so that they are neither choices of <group> nor groups in --help
        cs.store(name=f"schema_{group}_{name}", node=node)


register()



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


def folder_neutral_keys() -> list[str]:
    """Overrides left out of run-folder names (``hydra.job.config.override_dirname.exclude_keys``):
    ``experiment`` (named by :func:`rundir` itself), ``suite`` (a split only chooses which
    instances run: each job's own keys name it) and the keys that do not change a trial's
    outcome, :data:`mbnav.results.NEUTRAL_KEYS`, so that a rerun changing them resumes the
    same folder."""
    from mbnav.results import NEUTRAL_KEYS

    return ["experiment", "suite", *NEUTRAL_KEYS]


for _name, _fn in (("mbnav.dirname", dirname), ("mbnav.rundir", rundir),
                   ("mbnav.neutral_keys", folder_neutral_keys)):
    if not OmegaConf.has_resolver(_name):
        OmegaConf.register_new_resolver(_name, _fn)
