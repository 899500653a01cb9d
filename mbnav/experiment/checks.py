"""What is refused before a run folder is made or a job starts (:func:`check_first`)."""

from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mbnav.config import fail
from mbnav.config.validation import validate
from mbnav.experiment.build import build_model, check_route_name, keyed, scaled_route
from mbnav.experiment.compose import CONF_DIR
from mbnav.run_folder import RunFolder


def folder_ok(key: str, folder: str | Path) -> None:
    """Refuse ``folder`` where it cannot become a writable folder: it, or its nearest existing
    ancestor, is a file or cannot be written. Nothing is created."""
    folder = Path(folder).expanduser()
    p = folder if folder.is_absolute() else Path.cwd() / folder
    while not p.exists() and p.parent != p:
        p = p.parent
    if not p.is_dir():
        raise fail(key, folder, f"a folder that can be written ({p} is a file)", as_typed=True)
    if not os.access(p, os.W_OK | os.X_OK):
        raise fail(key, folder, f"a folder that can be written ({p} is not writable)",
                   as_typed=True)


def check_first(cfg: DictConfig, folder_key: str | None = None, model: bool = True) -> None:
    """Refuse, in one line, what can be refused before a run folder is made or a job starts:
    the fence (:func:`mbnav.config.validate`), the model (built once, ``model``: an encoder
    that its readout cannot read), the route names, a scripted route at ``trial.v_train`` (two
    control periods, two views), ``cache_dir``, and the folder ``cfg.hydra.<folder_key>``
    (``run.dir`` or ``sweep.dir``) when ``folder_key`` is given."""
    from mbnav.nav import ROUTES, Vision
    from mbnav.nav.routes import RANDOM, check_random

    validate(cfg)
    world_matches_choice(cfg)
    keyed(cfg, ("vision",), Vision, **cfg.vision)
    if model:
        build_model(cfg, int(cfg.vision.size * cfg.vision.field_width), cfg.seed)
    names = [("route.name", cfg.route.name)]
    if cfg.route.get("train_name") is not None:
        names.append(("route.train_name", cfg.route.train_name))
    for key, name in names:
        check_route_name(name, key)
    if cfg.route.name in ROUTES:          # a planned route is checked when it is planned
        scaled_route(cfg, cfg.physics.control_dt)
    if RANDOM in (cfg.route.name, cfg.route.get("train_name")):   # seed, length: no planning
        check_random(cfg.route, cfg.world.name)
    if cfg.cache_dir not in (None, ""):
        folder_ok("cache_dir", cfg.cache_dir)
    if folder_key is not None:
        folder = OmegaConf.select(cfg, f"hydra.{folder_key}")
        folder_ok(f"hydra.{folder_key}", folder)
        if folder_key == "run.dir" and Path(folder).is_dir():
            RunFolder(folder).check_layout()   # trials/ a folder, trials.csv a file, ...


def world_matches_choice(cfg: DictConfig) -> None:
    """Refuse ``world.name=X`` that differs from the world option chosen (``world=...``): the
    other keys would keep that option's values (``world.name=tussocks`` would take the
    apartment's texel size), so a world is chosen with ``world=X``."""
    choice = OmegaConf.select(cfg, "hydra.runtime.choices.world", default=None)
    path = Path(CONF_DIR) / "world" / f"{choice}.yaml"
    if choice is None or not path.is_file():
        return
    expected = OmegaConf.load(path).get("name")
    if expected is not None and cfg.world.name != expected:
        raise fail("world.name", cfg.world.name, f"{expected}, the name of world={choice} "
                   f"(choose another world with world={cfg.world.name}, which sets that "
                   "world's own defaults, not with world.name)", as_typed=True)
