"""The fence of a composed config: every key's type, range and relations, checked in one place.

:func:`validate` runs before anything is built or allocated, and raises the project's one-line
``ValueError("<key>=<value> is invalid: must be <allowed>")`` for the first bad value:

1. unknown keys (``+foo=1``, ``+encoder.bar=2``): every key must be a field of its schema
   (:mod:`mbnav.config`);
2. run-time sizes (``encoder.n_pn``, ``encoder.seed``, ``readout.n_kc``, ``readout.seed``) must
   stay ``???``;
3. each numeric key against its rule in :data:`mbnav.config.rules.FENCE` (type, finite, range);
4. relations: a known world, texture keys only for textured worlds,
   1 <= k = round(κ·N_KC) <= N_KC − 1, fan_in <= N_PN, physics_dt divides control_dt, a trial
   lasts at least one control period, snapshot_interval is a multiple of control_dt, the fields
   fit in the view, and the view in the render;
5. the model's memory, estimated from its sizes, against :data:`MAX_MODEL_BYTES`.
"""

from __future__ import annotations

import dataclasses
import os
import typing

from omegaconf import DictConfig, OmegaConf

from mbnav.config import CHOICES, FENCE, check_kappa, fail, invalid

#: Keys that :func:`mbnav.experiment.build_model` fills in; a user value would be silently wrong.
RUNTIME = ("encoder.n_pn", "encoder.seed", "readout.n_kc", "readout.seed")


def _memory_limit() -> int:
    try:
        ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        ram = 16 * 2**30
    return min(16 * 2**30, ram // 2)


#: Largest model (encoder weights + stored codes) a run may allocate: half the RAM, at most 16 GiB.
MAX_MODEL_BYTES = _memory_limit()


def _schema_fields(cls) -> dict[str, object]:
    return typing.get_type_hints(cls)


def _option_schema(group: str, node: DictConfig) -> type | None:
    """The schema of a group option, found by its ``_target_``; for a target without one (a
    class of one's own), its constructor's arguments (:func:`mbnav.models.protocols.target_schema`;
    None if it takes ``**kwargs``)."""
    from mbnav.config import schema as config

    target = node.get("_target_")
    schema = next((cls for g, _, cls in config.OPTIONS
                   if g == group and getattr(cls, "_target_", None) == target), None)
    if schema is None and target is not None:   # a class of one's own: its constructor's keys
        from mbnav.models.protocols import target_schema

        schema = target_schema(group, node.keys(), target,
                               [k.split(".", 1)[1] for k in RUNTIME if k.startswith(group + ".")])
    return schema


_GROUPS = ("encoder", "readout", "steering", "world", "route")


def _group_options(group: str) -> list[str]:
    """The options of config group ``group`` (conf/<group>/*.yaml, in a checkout or the wheel)."""
    from pathlib import Path

    here = Path(__file__).resolve().parent.parent          # mbnav/
    for conf in (here / "conf", here.parent / "conf"):    # the wheel's mbnav/conf, a checkout's
        if (conf / "config.yaml").is_file():
            return sorted(p.stem for p in (conf / group).glob("*.yaml"))
    return []


def _deleted(key: str, allowed: str) -> ValueError:
    return fail(key, "<deleted>", f"{allowed}; ~{key} deletes what the run needs",
                as_typed=True)


def check_present_keys(cfg: DictConfig) -> None:
    """Refuse a config missing a section or key that its schema declares (``~trial``,
    ``~camera``, ``~trial.duration``, ``~encoder``): set a value instead of deleting it."""
    from mbnav.config import schema as config

    top = _schema_fields(config.Config)
    for name, hint in top.items():
        if name not in cfg or cfg[name] is None and (name in _GROUPS
                                                     or dataclasses.is_dataclass(hint)):
            if name in _GROUPS:
                raise _deleted(name, f"one of {', '.join(_group_options(name))} "
                                     f"(choose it with {name}=...)")
            if dataclasses.is_dataclass(hint):
                raise _deleted(name, "a section with keys "
                                     f"{', '.join(_schema_fields(hint))}")
            raise _deleted(name, f"set (e.g. {name}=<value>)")
        node = cfg[name] if isinstance(cfg[name], DictConfig) else None
        if node is None:
            continue
        if dataclasses.is_dataclass(hint):
            cls = hint
        else:
            target = node.get("_target_")
            cls = next((c for g, _, c in config.OPTIONS
                        if g == name and getattr(c, "_target_", None) == target), None)
        if cls is None:
            continue
        present = {k for k in node.keys()
                   if not (cls is hint and OmegaConf.is_missing(node, k))}  # ??? = deleted
        fields = _schema_fields(cls)
        if cls is hint and not present & set(fields):     # a schema's section, emptied
            if name in _GROUPS:
                raise _deleted(name, f"one of {', '.join(_group_options(name))} "
                                     f"(choose it with {name}=...)")
            raise _deleted(name, f"a section with keys {', '.join(fields)}")
        for key in fields:
            if key not in present:
                raise _deleted(f"{name}.{key}", f"set (e.g. {name}.{key}=<value>)")


def check_known_keys(cfg: DictConfig) -> None:
    """Refuse keys that no schema declares (they would be ignored, and name the run folder)."""
    from mbnav.config import schema as config

    top = _schema_fields(config.Config)
    for name in cfg.keys():
        if name == "hydra":
            continue
        if name not in top:
            raise invalid(name, OmegaConf.select(cfg, name), f"the config has no key {name!r} "
                          f"(keys: {', '.join(sorted(top))})", as_typed=True)
        node = cfg[name] if isinstance(cfg[name], DictConfig) else None
        if node is None:
            continue
        hint = top[name]
        cls = hint if dataclasses.is_dataclass(hint) else _option_schema(name, node)
        if cls is None:
            continue
        known = _schema_fields(cls)
        for key in node.keys():
            if key not in known:
                value = OmegaConf.select(node, str(key), throw_on_missing=False)
                raise invalid(f"{name}.{key}", value, f"{name} has no key {key!r} (keys: "
                              f"{', '.join(k for k in known if k != '_target_')})", as_typed=True)


def _leaves(cfg: DictConfig) -> dict[str, object]:
    """``{"encoder.n_kc": 8000, ...}``; ``???`` stays the string ``"???"``."""
    out: dict[str, object] = {}

    def walk(node, prefix):
        for key in node.keys():
            if prefix == "" and key == "hydra":
                continue
            if OmegaConf.is_missing(node, key):
                out[f"{prefix}{key}"] = "???"
                continue
            value = node[key]
            if isinstance(value, DictConfig):
                walk(value, f"{prefix}{key}.")
            else:
                out[f"{prefix}{key}"] = value
    walk(cfg, "")
    return out


def model_bytes(flat: dict[str, object]) -> int:
    """Estimated bytes of the model's weights and stored codes for 100 training views."""
    target = str(flat.get("encoder._target_", ""))
    n_pn = int(flat["vision.size"]) * int(flat["vision.field_width"])
    n_kc = int(flat.get("encoder.n_kc", n_pn)) if "encoder.n_kc" in flat else n_pn
    views = 100
    if target.endswith("FlyHash"):        # CSR int32 indices, priorities, float activations
        weights = n_kc * (4 * float(flat["encoder.fan_in"]) + 12)
    elif target.endswith("LSH"):          # dense float32 W, drawn in float64
        weights = 12 * n_kc * n_pn
    else:
        weights = 0
    return int(weights + views * n_kc * (4 + 8 + 1))


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def _check_memory(flat: dict[str, object]) -> None:
    need = model_bytes(flat)
    if need <= MAX_MODEL_BYTES or "encoder.n_kc" not in flat:
        return
    per_kc = need / int(flat["encoder.n_kc"])
    raise fail("encoder.n_kc", flat["encoder.n_kc"],
               f"small enough for memory: the model would need about {_gib(need)}, the limit "
               f"is {_gib(MAX_MODEL_BYTES)} (at these sizes encoder.n_kc <= "
               f"{int(MAX_MODEL_BYTES / per_kc)})")


def _whole(ratio: float) -> bool:
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-6 * max(1.0, ratio)


def check_relations(f: dict[str, object]) -> None:
    """Relations between keys of the flat config ``f`` (each key already in its own range)."""
    from mbnav.sim.worlds import WORLD_OPTIONS, WORLDS

    world = f.get("world.name")
    if world not in WORLDS:
        raise fail("world.name", world, f"one of {', '.join(sorted(WORLDS))}")
    for key in sorted({k for keys in WORLD_OPTIONS.values() for k in keys}):
        value = f.get(f"world.{key}")
        if value is not None and key not in WORLD_OPTIONS.get(world, ()):
            takers = ", ".join(f"world={w}" for w, keys in sorted(WORLD_OPTIONS.items())
                               if key in keys)
            raise fail(f"world.{key}", value, f"null for world.name={world}, which does not take "
                       f"it ({takers} does; choose a world with world=..., not world.name)")
    if isinstance(f.get("encoder.kappa"), float) and isinstance(f.get("encoder.n_kc"), int):
        check_kappa(f["encoder.kappa"], f["encoder.n_kc"], "encoder.kappa", "encoder.n_kc")
    size, width = f["vision.size"], f["vision.field_width"]
    n_pn = size * width
    if isinstance(f.get("encoder.fan_in"), float) and f["encoder.fan_in"] > n_pn:
        raise fail("encoder.fan_in", f["encoder.fan_in"],
                   f"<= N_PN = vision.size * vision.field_width = {n_pn}")
    if size > f["camera.render_size"]:
        raise fail("vision.size", size, f"<= camera.render_size={f['camera.render_size']}")
    lift, height = f.get("noise.camera_height"), f["camera.camera_height"]
    if isinstance(lift, float) and not 0.0 < height + lift <= 3.0:   # as mbnav.nav.noise says
        raise fail("noise.camera_height", lift, "such that camera.camera_height + "
                   f"noise.camera_height lies in (0, 3] m (camera.camera_height={height:g})")
    if width > size:
        raise fail("vision.field_width", width, f"<= vision.size={size}")
    for col in ("left", "middle", "right"):
        if f[f"vision.{col}"] + width > size:
            raise fail(f"vision.{col}", f[f"vision.{col}"],
                       f"in [0, {size - width}] so that the field (vision.field_width={width}) "
                       f"fits in the view (vision.size={size})")
    dt, step = f["physics.control_dt"], f["physics.physics_dt"]
    if not _whole(dt / step):
        raise fail("physics.physics_dt", step,
                   f"a whole fraction of physics.control_dt={dt} (control_dt / physics_dt an "
                   "integer >= 1, e.g. 1/240)")
    duration = f.get("trial.duration")
    if duration is not None and duration < dt:
        raise fail("trial.duration", duration, f">= physics.control_dt={dt} (one control period)")
    if not _whole(f["trial.snapshot_interval"] / dt):
        raise fail("trial.snapshot_interval", f["trial.snapshot_interval"],
                   f"a positive multiple of physics.control_dt={dt}")


def validate(cfg: DictConfig) -> None:
    """Raise ValueError naming key, value and allowed range for the first bad value in ``cfg``."""
    check_present_keys(cfg)
    check_known_keys(cfg)
    flat = _leaves(cfg)
    for key in RUNTIME:
        if flat.get(key, "???") != "???":
            raise fail(key, flat[key], "left unset (???): it is filled in at run time")
    for key, rule in FENCE.items():
        if key in flat and flat[key] != "???":
            flat[key] = rule.check(key, flat[key])
    for key, allowed in CHOICES.items():
        if key in flat and flat[key] not in allowed:
            raise fail(key, flat[key], f"one of {list(allowed)}")
    check_relations(flat)
    _check_memory(flat)
