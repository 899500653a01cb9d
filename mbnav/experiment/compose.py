"""The app's config outside a Hydra job, and what is read from it: :data:`CONF_DIR`,
:func:`compose`, :func:`trial_params` (a trial's flattened parameters), :func:`config_defaults`
(today's default of every key), :func:`world_options`, :func:`cache_dir`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from mbnav import results as res
from mbnav.config import schema as _schema  # noqa: F401  (registers conf/'s schemas, resolvers)

# conf/: the wheel installs it as the package mbnav.conf (mbnav/conf/); a checkout or an
# editable install has it beside the package, at the top of the repository.
# conf/: the wheel installs it as the package mbnav.conf (mbnav/conf/); a checkout or an
# editable install has it beside the package, at the top of the repository.
CONF_DIR = str(next(d for d in (Path(__file__).resolve().parents[1] / "conf",
                                Path(__file__).resolve().parents[2] / "conf")
                    if (d / "config.yaml").is_file()))
def compose(overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """The app's config (conf/config.yaml) with ``overrides`` as typed on the command line,
    outside a Hydra job: for scripts, benchmarks and the fitness check, e.g.
    ``build_model(compose(["encoder=lsh", "encoder.n_kc=4000"]), 726, seed=0)``."""
    from hydra import compose as _compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return _compose(config_name="config", overrides=list(overrides))
def world_options(cfg) -> dict:
    """The world's knobs beyond name and seed that are set (null keys keep the world's default)."""
    return {k: v for k, v in cfg.world.items() if k not in ("name", "seed") and v is not None}


def cache_dir(cfg: DictConfig) -> str | None:
    """``cfg.cache_dir``, relative paths taken from the folder the command started in."""
    if cfg.cache_dir in (None, ""):
        return None
    try:
        start = Path(HydraConfig.get().runtime.cwd)
    except ValueError:  # run() called outside Hydra (tests, notebooks)
        start = Path.cwd()
    return str(start / Path(cfg.cache_dir).expanduser())


def trial_params(cfg: DictConfig, trial: int, n_pn: int, n_out: int, v_train: float,
                 v_test: float) -> dict:
    """Every parameter of trial ``trial``, flattened, with the run-time ``???`` values filled."""
    p = res.flatten(OmegaConf.to_container(cfg, resolve=True))
    for part, sizes in (("encoder", {"n_pn": n_pn, "seed": cfg.seed + trial}),
                        ("readout", {"n_kc": n_out, "seed": cfg.seed + trial})):
        for k, v in sizes.items():
            if f"{part}.{k}" in p and OmegaConf.is_missing(cfg[part], k):
                p[f"{part}.{k}"] = v
    p["trial.v_train"] = v_train
    p["trial.v_test"] = v_test
    return p


#: The config groups whose option files hold defaults (conf/<group>/<option>.yaml).
_GROUPS = ("encoder", "readout", "steering", "world", "route")
#: The key that names a group's option in its values (a route's and a world's ``name``).
_OPTION_KEY = {"encoder": "_target_", "readout": "_target_", "steering": "_target_",
               "world": "name", "route": "name"}


def _yaml_values(path: Path) -> dict:
    """The values a YAML file of conf/ writes (its defaults list and ``hydra`` left out)."""
    tree = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
    return {k: v for k, v in tree.items() if k not in ("defaults", "hydra")}


def _option(cfg: DictConfig, group: str) -> str | None:
    """The option of ``group`` that ``cfg`` was composed from: Hydra's choice in a Hydra job
    (where it names the same target, or world / route, as ``cfg``), else the option file whose
    values name the same one and agree with ``cfg`` on the most keys (ties: the first by name)."""
    node = cfg.get(group)
    if not isinstance(node, DictConfig):
        return None
    mine = {k: node[k] for k in node if not OmegaConf.is_missing(node, k)}
    key = _OPTION_KEY[group]
    if HydraConfig.initialized():
        choice = HydraConfig.get().runtime.choices.get(group)
        path = Path(CONF_DIR) / group / f"{choice}.yaml"
        if choice and path.is_file() and _yaml_values(path).get(key) == mine.get(key):
            return str(choice)
    best, score = None, -1
    for path in sorted((Path(CONF_DIR) / group).glob("*.yaml")):
        values = _yaml_values(path)
        if values.get(key) != mine.get(key):
            continue
        agree = sum(values.get(k) == v for k, v in mine.items())
        if agree > score:
            best, score = path.stem, agree
    return best


def config_defaults(cfg: DictConfig) -> dict[str, Any]:
    """Today's default of every key, flattened, for ``cfg``'s group options: conf/config.yaml
    and conf/<group>/<option>.yaml as written (no overrides, no experiment; ``???`` left out).
    A key added to the config after a folder's trials were run counts at this value."""
    tree = _yaml_values(Path(CONF_DIR) / "config.yaml")
    for group in _GROUPS:
        option = _option(cfg, group)
        path = Path(CONF_DIR) / group / f"{option}.yaml"
        if option is not None and path.is_file():
            tree[group] = _yaml_values(path)
    return {k: v for k, v in res.flatten(tree).items()
            if not (isinstance(v, str) and (v == "???" or "${" in v))}
