"""One source per default: where a constructor of the package has a default for a value that
``conf/`` sets, the two agree, so ``FlyHash(726, 8000)`` in Python is the model that
``python -m mbnav.run`` builds. The YAML files are read as files (no Hydra composition), and the
constructors' defaults with ``inspect.signature``."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
from hydra.utils import get_class
from omegaconf import OmegaConf

import mbnav
from mbnav.experiment import CONF_DIR

CONF = Path(CONF_DIR)
#: Groups whose options name a constructor by ``_target_``.
TARGET_GROUPS = tuple(g for g in ("encoder", "readout", "steering") if (CONF / g).is_dir())


def _yaml(path: Path) -> dict:
    node = OmegaConf.load(path)
    return {k: v for k, v in OmegaConf.to_container(node, resolve=False).items()
            if k != "defaults"}


def _defaults(fn) -> dict:
    """The parameters of ``fn`` that have a default, with it."""
    return {n: p.default for n, p in inspect.signature(fn).parameters.items()
            if p.default is not inspect.Parameter.empty}


def _options() -> list[tuple[str, str, dict]]:
    return [(g, p.stem, _yaml(p)) for g in TARGET_GROUPS
            for p in sorted((CONF / g).glob("*.yaml")) if "_target_" in _yaml(p)]


def _home(target: str) -> str | None:
    """The option that a target's defaults follow: the option its schema is registered under
    (``readout=mbon`` for ``MBON``), else the one option naming it."""
    from mbnav.config.schema import OPTIONS

    named = [name for g, name, cls in OPTIONS if getattr(cls, "_target_", None) == target]
    naming = [name for _, name, node in _options() if node["_target_"] == target]
    return named[0] if named else (naming[0] if len(naming) == 1 else None)


def _same(a, b) -> bool:
    return a == b and type(a) is type(b) or (isinstance(a, float) and isinstance(b, int)
                                             and not isinstance(b, bool) and a == b)


def test_every_target_option_is_covered():
    options = _options()
    assert {g for g, _, _ in options} == set(TARGET_GROUPS) >= {"encoder", "readout"}
    assert {"flyhash", "lsh", "perfect", "memory", "mbon", "mbon_graded"} <= \
        {name for _, name, _ in options}
    assert all(_home(node["_target_"]) is not None for _, _, node in options)


@pytest.mark.parametrize("group,name,node", _options(), ids=lambda v: v if isinstance(v, str)
                         else None)
def test_constructor_defaults_are_the_yaml_values(group, name, node):
    """Each key of the option whose value is set (not ``???``, filled in at run time) agrees
    with its constructor's default, in value and type (0.1, not 0.05; 1.0 may stand for 1).
    An option that is not its target's home (``readout=mbon_graded`` for ``MBON``) writes
    every key that has a default, so none is taken silently."""
    cls = get_class(node["_target_"])
    defaults = _defaults(cls)
    keys = {k: v for k, v in node.items() if k != "_target_" and v != "???"}
    assert set(keys) <= set(inspect.signature(cls).parameters), (name, sorted(keys))
    if _home(node["_target_"]) == name:
        wrong = {k: (defaults.get(k, "<no default>"), v) for k, v in keys.items()
                 if k in defaults and not _same(v, defaults[k])}
        assert not wrong, f"{group}={name}: constructor default vs YAML: {wrong}"
    else:
        unset = sorted(set(defaults) - set(node) - {"seed"})
        assert not unset, f"{group}={name} leaves {unset} to {cls.__name__}'s defaults"


def test_flyhash_default_kappa_is_the_app_kappa():
    from mbnav.models import FlyHash

    assert FlyHash(726, 1000).kappa == _yaml(CONF / "encoder" / "flyhash.yaml")["kappa"] == 0.1


def _config() -> dict:
    return _yaml(CONF / "config.yaml")


def test_simulation_defaults_are_config_yaml_robot_camera_physics_and_world():
    """``Simulation(seed)`` is conf/config.yaml's robot, camera and physics, and its default
    world (the ``world:`` entry of the defaults list) at that world's seed."""
    from mbnav.sim import Simulation

    defaults, cfg = _defaults(Simulation), _config()
    for section in ("robot", "camera", "physics"):
        for key, value in cfg[section].items():
            assert key in defaults, f"{section}.{key} is no Simulation argument"
            assert _same(value, defaults[key]), (f"{section}.{key}", value, defaults[key])
    entries = OmegaConf.to_container(OmegaConf.load(CONF / "config.yaml"))["defaults"]
    world = next(e["world"] for e in entries if isinstance(e, dict) and "world" in e)
    assert defaults["world"] == mbnav.DEFAULT_WORLD == world
    assert defaults["world_seed"] == _yaml(CONF / "world" / f"{world}.yaml")["seed"]


def test_camera_defaults_are_config_yaml_camera():
    from mbnav.sim.camera import Camera

    d, cam = _defaults(Camera), _config()["camera"]
    assert (d["size"], d["fov_deg"], d["height"]) == \
        (cam["render_size"], cam["fov_deg"], cam["camera_height"])


def test_vision_defaults_are_config_yaml_vision():
    """``Vision()`` is the app's ``Vision(**cfg.vision)``."""
    from mbnav.nav import Vision

    defaults = _defaults(Vision)
    for key, value in _config()["vision"].items():
        assert key in defaults and _same(value, defaults[key]), (f"vision.{key}", value,
                                                                 defaults.get(key))


def test_noise_defaults_are_no_noise():
    """``Noise()`` is noise-free on purpose (a zero, not a second copy of conf/config.yaml's
    tuned ``noise`` values): every key of the YAML is an argument, and each default is 0."""
    from mbnav.nav import Noise

    defaults = _defaults(Noise)
    assert set(_config()["noise"]) == set(defaults)
    assert all(v == 0 for v in defaults.values()), defaults


@pytest.mark.parametrize("path", sorted((CONF / "world").glob("*.yaml")), ids=lambda p: p.stem)
def test_world_builders_default_to_their_yaml(path):
    """Each world's builder (``mbnav.sim.worlds.WORLDS``) defaults every knob it takes, and
    its seed, to the values in conf/world/<name>.yaml (the tussock field's 180 clumps, ...)."""
    from mbnav.sim.worlds import WORLD_OPTIONS, WORLDS

    node = _yaml(path)
    builder = WORLDS[node["name"]]
    defaults = _defaults(builder)
    knobs = WORLD_OPTIONS.get(node["name"], ())
    assert _same(node["seed"], next(iter(inspect.signature(builder).parameters.values())).default)
    for key in knobs:
        assert _same(node[key], defaults[key]), (f"world={node['name']}", key, node[key],
                                                 defaults[key])
    assert all(node[k] is None for k in node if k not in (*knobs, "name", "seed")), node
