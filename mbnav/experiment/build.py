"""The factories of the app: :func:`build_model` (the one model factory), :func:`build_steering`
(the trial's steering policy), :func:`build_sim`, :func:`build_route` / :func:`scaled_route`
and :func:`training_views` (the views a model learns)."""

from __future__ import annotations

import dataclasses
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf, open_dict

from mbnav.config import fail
from mbnav.config.errors import one_line
from mbnav.experiment.compose import cache_dir, world_options

#: True when the user asked for tracebacks (HYDRA_FULL_ERROR=1): a model's constructor error is
#: raised as it is, not turned into one line (set by mbnav.cli.run.cli).
RAW_ERRORS = False


def _sized(group: DictConfig, name: str, sizes: dict[str, Any]) -> Any:
    """``instantiate(group)`` with ``sizes`` filled in where the YAML says ``???``, or where the
    key is absent and the constructor takes it (a class of one's own, docs/own_model.md). Model
    errors get the group's prefix (``kappa=2 ...`` → ``encoder.kappa=2 ...``); any other error of
    the constructor becomes one line naming ``<name>._target_``."""
    from mbnav.models.protocols import constructor_arguments, locate

    target = group.get("_target_")
    args = constructor_arguments(locate(target, f"{name}._target_")) if target else None
    taken = args[0] if args is not None else ()
    fill = {k: v for k, v in sizes.items()
            if (k in group.keys() and OmegaConf.is_missing(group, k))
            or (k not in group.keys() and k in taken)}
    node = OmegaConf.merge(group, {})
    with open_dict(node):          # a key the constructor takes that the option's schema lacks
        node.update(fill)
    try:
        return hydra.utils.instantiate(node)
    except Exception as err:  # instantiate wraps constructor errors in InstantiationException
        cause = err.__cause__ if err.__cause__ is not None else err
        msg = str(cause).splitlines()[0] if str(cause) else repr(cause)
        key = msg.split("=", 1)[0]
        if isinstance(cause, ValueError) and key in group.keys():
            raise ValueError(f"{name}.{msg}") from None
        if isinstance(cause, ValueError) and " is invalid: " in msg:
            raise ValueError(msg) from None
        if RAW_ERRORS or not isinstance(cause, (TypeError, ValueError)):
            raise
        keys = ", ".join(f"{k}={v}" for k, v in OmegaConf.to_container(node).items()
                         if k != "_target_")
        raise fail(f"{name}._target_", target, f"constructible from the {name} keys ({keys}): "
                   f"it raised {type(cause).__name__}: {msg} (HYDRA_FULL_ERROR=1 shows the "
                   "traceback)", as_typed=True) from err
def build_model(cfg: DictConfig, n_pn: int, seed: int):
    """MushroomBody(encoder, readout) with ``n_pn`` PNs and encoder seed ``seed``: the one model
    factory of the app, the controls, the fitness check and the benchmarks. Each part is checked
    against its protocol (:func:`mbnav.models.protocols.check_built`) as it is built, so a
    class of one's own that lacks a member fails in one line naming ``<group>._target_``."""
    from mbnav.models import Encoder, MushroomBody, Readout
    from mbnav.models.protocols import check_built

    encoder = _sized(cfg.encoder, "encoder", {"n_pn": n_pn, "seed": seed})
    check_built(encoder, Encoder, "encoder._target_", cfg.encoder.get("_target_"), n_pn)
    readout = _sized(cfg.readout, "readout", {"n_kc": encoder.n_out, "seed": seed})  # InfoMax's W
    check_built(readout, Readout, "readout._target_", cfg.readout.get("_target_"))
    return MushroomBody(encoder, readout)


def build_steering(cfg: DictConfig):
    """The steering policy of ``steering=`` (``conf/steering/<name>.yaml``: ``_target_`` and its
    constructor's arguments), fresh for one trial; errors name ``steering.<key>``."""
    return _sized(cfg.steering, "steering", {})


def keyed(cfg: DictConfig, sections: tuple[str, ...], make, *args, **kwargs):
    """``make(*args, **kwargs)``; a ValueError naming ``control_dt`` becomes ``physics.control_dt``
    (the key as the user types it), if one of ``sections`` holds that key."""
    try:
        return make(*args, **kwargs)
    except ValueError as err:
        key = str(err).split("=", 1)[0]
        section = next((s for s in sections if key in cfg[s]), None)
        if section is None:
            raise
        raise ValueError(f"{section}.{err}") from None


def build_sim(cfg: DictConfig):
    from mbnav.sim import Simulation

    return keyed(cfg, ("robot", "camera", "physics"), Simulation, cfg.world.seed,
                  world=cfg.world.name, world_options=world_options(cfg), **cfg.robot,
                  **cfg.camera, **cfg.physics)
def training_views(cfg: DictConfig, sim, route, vision, v_train: float):
    """Training along ``route``; with ``route.train_name`` set, the views are those of that other
    route (driven at its own speed, or ``trial.v_train``) while the start, the path and the end
    that trials are scored against stay ``route``'s: the "memory of another route" control."""
    from mbnav.nav import train

    kw = dict(snapshot_interval=cfg.trial.snapshot_interval, cache_dir=cache_dir(cfg))
    training = train(sim, route, vision, **kw)
    other = cfg.route.get("train_name")
    if other is None or other == route.name:
        return training
    learned = build_route(cfg, other, "route.train_name")
    if cfg.trial.v_train is not None:
        learned = learned.scaled(v_train)
    return dataclasses.replace(training, views=train(sim, learned, vision, **kw).views)
def build_route(cfg: DictConfig, name: str | None = None, key: str = "route.name"):
    """Route ``name`` (default ``route.name``) resolved by the registry
    (:func:`mbnav.nav.routes.resolve_route`) from ``cfg.route`` on this config's world and seed:
    scripted, planned, a world's trail or random (``route.seed``, ``route.length``). ``key``
    names the config key in the one-line errors (an unknown name, a plan that fails)."""
    from mbnav.nav.routes import RANDOM, resolve_route, route_kind

    name = cfg.route.name if name is None else name
    check_route_name(name, key)
    if route_kind(name) == "scripted":
        return resolve_route(name, None)
    from mbnav.sim import make_world

    world = make_world(cfg.world.name, cfg.world.seed, **world_options(cfg))
    if name == RANDOM:      # its own one-line errors name route.seed and route.length
        return resolve_route({**cfg.route, "name": name}, world)
    try:
        return resolve_route(name, world)
    except ValueError as err:
        raise fail(key, name, f"a route that can be planned on world.name={cfg.world.name} "
                   f"world.seed={cfg.world.seed} (planning it failed: {one_line(err)})",
                   as_typed=True) from None


#: The trials' speed when ``trial.v_test`` is null: the paper's slower test, 0.4 · v_train.
TEST_SPEED_RATIO = 0.4


def v_test_for(cfg: DictConfig, v_train: float) -> float:
    """``trial.v_test``, or :data:`TEST_SPEED_RATIO` · ``v_train`` when it is null."""
    return float(cfg.trial.v_test) if cfg.trial.v_test is not None else TEST_SPEED_RATIO * v_train


def scaled_route(cfg: DictConfig, control_dt: float):
    """The route at ``trial.v_train``. ValueError if it would last under two control periods,
    or if ``trial.snapshot_interval`` would leave it fewer than two views."""
    route = build_route(cfg)
    v_train = float(cfg.trial.v_train) if cfg.trial.v_train is not None else route.speed()
    scaled = route.scaled(v_train)
    if scaled.duration() < 2 * control_dt:
        fastest = route.speed() * route.duration() / (2 * control_dt)
        raise fail("trial.v_train", cfg.trial.v_train, f"<= {fastest:.3g} m/s, so that "
                   f"route={cfg.route.name} lasts at least two control periods")
    viewed = scaled.duration() if scaled.last_view is None else scaled.last_view
    interval = float(cfg.trial.snapshot_interval)
    if interval > viewed + 1e-9:      # views at t = 0, interval, ... up to ``viewed``
        raise fail("trial.snapshot_interval", cfg.trial.snapshot_interval,
                   f"<= {viewed:.3g} s, so that route={cfg.route.name} ({viewed:.3g} s of views "
                   f"at {v_train:.3g} m/s) gives at least 2 views (it would give 1)")
    return scaled, v_train


def check_route_name(name: str, key: str) -> None:
    """Refuse a route name unknown to the registry (:func:`mbnav.nav.routes.check_route_name`)."""
    from mbnav.nav.routes import check_route_name as check

    check(name, key)
