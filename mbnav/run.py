"""``python -m mbnav.run``: compose → instantiate → train on the route → run trials → write files.

    python -m mbnav.run encoder=flyhash                   # default experiment, about a minute
    python -m mbnav.run encoder=lsh encoder.n_kc=4000 trials=100
    python -m mbnav.run readout=mbon steering.alpha=0     # blind control
    python -m mbnav.run -m experiment=paper_fig3          # the paper's grid on joblib
    python -m mbnav.run -m experiment=smoke hydra/launcher=submitit_slurm   # on a cluster

Trial ``i`` builds its own mushroom body: encoder seed ``seed + i`` (its own random W) and noise
from ``np.random.default_rng([seed, i])``, so any trial can be recomputed alone and a rerun
into the same folder skips the trials already written (mbnav.results). ``main(cfg)`` is the
thin Hydra entry point over :func:`run`; :func:`cli` turns bad input into one line on stderr.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import signal
import sys
import tempfile
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict
from tqdm import tqdm

from mbnav import config as _config
from mbnav import results as res
from mbnav.checks import fail
from mbnav.cli_errors import is_bad_input, one_line
from mbnav.workers import exit_with_parent, mark_launcher, stop_descendants

# conf/: the wheel installs it as the package mbnav.conf (mbnav/conf/); a checkout or an
# editable install has it beside the package, at the top of the repository.
CONF_DIR = str(next(d for d in (Path(__file__).resolve().parent / "conf",
                                Path(__file__).resolve().parent.parent / "conf")
                    if (d / "config.yaml").is_file()))
log = logging.getLogger(__name__)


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
        if _FULL_ERROR or not isinstance(cause, (TypeError, ValueError)):
            raise
        keys = ", ".join(f"{k}={v}" for k, v in OmegaConf.to_container(node).items()
                         if k != "_target_")
        raise ValueError(f"{name}._target_={target} is invalid: must be constructible from "
                         f"the {name} keys ({keys}): it raised {type(cause).__name__}: {msg} "
                         "(HYDRA_FULL_ERROR=1 shows the traceback)") from err


def compose(overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """The app's config (conf/config.yaml) with ``overrides`` as typed on the command line,
    outside a Hydra job: for scripts, benchmarks and the fitness check, e.g.
    ``build_model(compose(["encoder=lsh", "encoder.n_kc=4000"]), 726, seed=0)``."""
    from hydra import compose as _compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return _compose(config_name="config", overrides=list(overrides))


def build_model(cfg: DictConfig, n_pn: int, seed: int):
    """MushroomBody(encoder, readout) with ``n_pn`` PNs and encoder seed ``seed``: the one model
    factory of the app, the controls, the fitness check and the benchmarks. Each part is checked
    against its protocol (:func:`mbnav.models.protocols.check_built`) as it is built, so a
    class of one's own that lacks a member fails in one line naming ``<group>._target_``."""
    from mbnav.models import Encoder, MushroomBody, Readout
    from mbnav.models.protocols import check_built

    encoder = _sized(cfg.encoder, "encoder", {"n_pn": n_pn, "seed": seed})
    check_built(encoder, Encoder, "encoder._target_", cfg.encoder.get("_target_"), n_pn)
    readout = _sized(cfg.readout, "readout", {"n_kc": encoder.n_out})
    check_built(readout, Readout, "readout._target_", cfg.readout.get("_target_"))
    return MushroomBody(encoder, readout)


def _keyed(cfg: DictConfig, sections: tuple[str, ...], make, *args, **kwargs):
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

    return _keyed(cfg, ("robot", "camera", "physics"), Simulation, cfg.world.seed,
                  world=cfg.world.name, world_options=world_options(cfg), **cfg.robot,
                  **cfg.camera, **cfg.physics)


def world_options(cfg) -> dict:
    """The world's knobs beyond name and seed that are set (null keys keep the world's default)."""
    return {k: v for k, v in cfg.world.items() if k not in ("name", "seed") and v is not None}


def _cache_dir(cfg: DictConfig) -> str | None:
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
                        ("readout", {"n_kc": n_out})):
        for k, v in sizes.items():
            if f"{part}.{k}" in p and OmegaConf.is_missing(cfg[part], k):
                p[f"{part}.{k}"] = v
    p["trial.v_train"] = v_train
    p["trial.v_test"] = v_test
    return p


#: The config groups whose option files hold defaults (conf/<group>/<option>.yaml).
_GROUPS = ("encoder", "readout", "world", "route")
#: The key that names a group's option in its values (a route's and a world's ``name``).
_OPTION_KEY = {"encoder": "_target_", "readout": "_target_", "world": "name", "route": "name"}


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


def _write_world_and_training(run_dir: Path, sim, route, training) -> None:
    world = sim.world.to_dict()
    world["route"] = {"name": route.name, "start": [float(v) for v in route.start],
                      "end": [float(v) for v in training.end], "length": float(training.length)}
    res.atomic_write_json(run_dir / res.WORLD_FILE, world)
    path = np.asarray(training.path)
    res.atomic_save_npz(run_dir / res.TRAINING_FILE, {
        "path": path, "t": path[:, 0], "x": path[:, 1], "y": path[:, 2], "theta": path[:, 3],
        "snapshot_poses": np.asarray(training.snapshot_poses), "views": np.asarray(training.views)})


def _training(cfg: DictConfig, sim, route, vision, v_train: float):
    """Training along ``route``; with ``route.train_name`` set, the views are those of that other
    route (driven at its own speed, or ``trial.v_train``) while the start, the path and the end
    that trials are scored against stay ``route``'s: the "memory of another route" control."""
    from mbnav.nav import train

    kw = dict(snapshot_interval=cfg.trial.snapshot_interval, cache_dir=_cache_dir(cfg))
    training = train(sim, route, vision, **kw)
    other = cfg.route.get("train_name")
    if other is None or other == route.name:
        return training
    learned = _route(cfg, other, "route.train_name")
    if cfg.trial.v_train is not None:
        learned = learned.scaled(v_train)
    return dataclasses.replace(training, views=train(sim, learned, vision, **kw).views)


def _output_dir() -> Path:
    if not HydraConfig.initialized():
        raise fail("run_dir", None, "a folder when run() is called outside a Hydra job")
    return Path(HydraConfig.get().runtime.output_dir)


def _writable(folder: Path, key: str = "hydra.run.dir") -> Path:
    """``folder``, created if needed, after writing and deleting a uniquely named probe file."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write_test.", suffix=".tmp"):
            pass
    except OSError as err:
        raise fail(key, folder, f"a writable folder ({err.strerror or err})",
                   as_typed=True) from None
    return folder


def _route(cfg: DictConfig, name: str | None = None, key: str = "route.name"):
    """Route ``name`` (default ``route.name``): a scripted route (mbnav.nav.ROUTES), or a planned
    one (mbnav.nav.planner.WAYPOINT_ROUTES) planned on this config's world and seed. ``key``
    names the config key in the one-line errors (an unknown name, a plan that fails)."""
    from mbnav.nav import ROUTES, get_route
    from mbnav.nav.planner import WAYPOINT_ROUTES

    name = cfg.route.name if name is None else name
    _route_name(name, key)
    if name in WAYPOINT_ROUTES and name not in ROUTES:
        from mbnav.fitness.routes import resolve_route
        from mbnav.sim import make_world

        world = make_world(cfg.world.name, cfg.world.seed, **world_options(cfg))
        try:
            return resolve_route(name, world)
        except ValueError as err:
            raise fail(key, name, f"a route that can be planned on world.name={cfg.world.name} "
                       f"world.seed={cfg.world.seed} (planning it failed: {one_line(err)})",
                       as_typed=True) from None
    return get_route(name)


def _scaled_route(cfg: DictConfig, control_dt: float):
    """The route at ``trial.v_train``. ValueError if it would last under two control periods,
    or if ``trial.snapshot_interval`` would leave it fewer than two views."""
    route = _route(cfg)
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


def run(cfg: DictConfig, run_dir: str | Path | None = None) -> dict:
    """Run (or resume) ``cfg.trials`` trials into ``run_dir`` (default: Hydra's output folder).

    Returns ``{"run_dir", "rows", "summary", "computed"}`` (``computed``: the trials this call
    ran; the others were on disk); writes the files of docs/architecture.md. The folder is
    locked meanwhile (:class:`mbnav.results.RunLock`): a second process waits, then resumes.
    The folder belongs to one config (``config.json``, :func:`mbnav.results.claim`): a run of
    another is refused in one line before anything is computed, unless ``fresh=true`` moves
    the earlier files aside; keys added to the config since count at :func:`config_defaults`.
    """
    _config.validate(cfg)
    import torch

    from mbnav.analysis import save_run_figures, wilson_interval
    from mbnav.nav import ROUTES, Noise, Vision
    from mbnav.nav.planner import WAYPOINT_ROUTES

    run_dir = _writable(Path(run_dir) if run_dir is not None else _output_dir())
    cache_dir = _cache_dir(cfg)
    if cache_dir is not None:
        _writable(Path(cache_dir), "cache_dir")
    torch.set_num_threads(cfg.threads)
    vision = _keyed(cfg, ("vision",), Vision, **cfg.vision)
    n_pn = int(cfg.vision.size * cfg.vision.field_width)
    probe = build_model(cfg, n_pn, cfg.seed)             # bad model settings fail before training
    if cfg.route.get("train_name") not in (None, *ROUTES, *WAYPOINT_ROUTES):
        raise ValueError(f"route.train_name={cfg.route.train_name!r} is invalid: must be null, "
                         f"a scripted route {sorted(ROUTES)} or a planned one "
                         f"{sorted(set(WAYPOINT_ROUTES) - set(ROUTES))}")
    route, v_train = _scaled_route(cfg, cfg.physics.control_dt)
    v_test = float(cfg.trial.v_test) if cfg.trial.v_test is not None else 0.4 * v_train
    params_of = lambda i: trial_params(  # noqa: E731
        cfg, i, n_pn, probe.encoder.n_out, v_train, v_test)
    noise = Noise(**cfg.noise)
    with res.RunLock(run_dir):       # a second process on this folder waits here
        defaults = config_defaults(cfg)
        default = lambda key: defaults.get(key, res.ABSENT)  # noqa: E731
        try:
            recorded = res.claim(run_dir, params_of(0), default, fresh=bool(cfg.get("fresh")))
            store = res.TrialStore(run_dir)
            rows, note = store.done_and_beyond(params_of, cfg.trials, default)
        except ValueError:
            res.restore_hydra_record(run_dir)   # Hydra rewrote .hydra/ for this refused command
            raise
        if recorded != res.trial_defining(params_of(0)):  # first run, or keys added since
            res.write_config(run_dir, params_of(0))
        res.keep_hydra_record(run_dir)
        todo = [i for i in range(cfg.trials) if i not in rows]
        sim = build_sim(cfg)
        try:
            training = _training(cfg, sim, route, vision, v_train)
            _write_world_and_training(run_dir, sim, route, training)
            if rows:
                log.info("resuming %s: %d of %d trials already done", run_dir, len(rows),
                         cfg.trials)
            for i in tqdm(todo, desc="trials", unit="trial", total=cfg.trials,
                          initial=cfg.trials - len(todo), dynamic_ncols=True):
                rows[i] = _one_trial(cfg, i, n_pn, sim, training, vision, noise, v_test,
                                     params_of(i))
                store.write(i, rows[i], rows[i].pop("_arrays"))
        finally:
            sim.close()
        ordered = [rows[i] for i in sorted(rows)]
        res.write_table(run_dir, ordered)
        summary = res.summarize(ordered, wilson_interval)
        summary["params"] = {k: v for k, v in params_of(0).items() if k != "encoder.seed"}
        if note:
            summary["note"] = note
        res.atomic_write_json(run_dir / res.SUMMARY_FILE, summary)
        if cfg.figures:
            save_run_figures(run_dir, frame=cfg.frame)
    return {"run_dir": run_dir, "rows": ordered, "summary": summary, "computed": todo}


def _one_trial(cfg, i, n_pn, sim, training, vision, noise, v_test, params) -> dict:
    """Trial ``i``: a fresh model (encoder seed ``seed + i``) learns the route, then drives."""
    from mbnav.models.readout_capacity import capacity_stats
    from mbnav.nav import run_trial

    model = build_model(cfg, n_pn, cfg.seed + i)        # run_trial resets it and learns the views
    result = run_trial(sim, model, training, vision=vision, v_test=v_test,
                       alpha=cfg.steering.alpha, duration=cfg.trial.duration,
                       success_radius=cfg.trial.success_radius, noise=noise,
                       rng=np.random.default_rng([cfg.seed, i]))
    bits = model.size_bits()
    row = {res.TRIAL: i, **params, **result.summary(), **capacity_stats(model, seed=cfg.seed + i),
           "n_views": len(training.views),
           "weights_bits": bits["weights"], "memory_bits": bits["memory"],
           "entropy_bound_bits": bits["entropy_bound"],
           "memory_compressed_bits": getattr(model.readout, "compressed_bits", lambda: None)(),
           "success_radius": cfg.trial.success_radius}
    row["_arrays"] = result.arrays()
    return row


def _title(run_dir: Path) -> str:
    try:
        choices = HydraConfig.get().runtime.choices
        name = f"encoder={choices.encoder} readout={choices.readout}"
    except ValueError:
        name = "mbnav run"
    return f"{name}  →  {run_dir}"


#: Keys that tell the rows of a sweep's table apart when they vary (the controls' conditions).
_TABLE_KEYS = ("readout.learning_rate", "route.name", "route.train_name", "steering.alpha")

#: What this process is computing, for the line an interrupt prints: the run folder (or the
#: sweep folder, whose run folders are its subfolders) and the trials asked for in all.
_PLAN: dict[str, Any] = {}
#: Jobs of this process's sweep that failed: (their overrides, one line), for the sweep's table.
SWEEP_FAILURES: list[tuple[list[str], str]] = []


def plan(folder: Path, trials: int, sweep: bool = False) -> None:
    """Record what this process computes (:data:`_PLAN`): ``trials`` trials in ``folder``."""
    _PLAN.update(folder=Path(folder), trials=int(trials), sweep=sweep)


def saved_trials() -> tuple[int, int]:
    """(trials saved in the planned folder, trials planned); (0, 0) before a plan."""
    if not _PLAN:
        return 0, 0
    pattern = "*/trials/[0-9]*.json" if _PLAN["sweep"] else "trials/[0-9]*.json"
    return sum(1 for _ in _PLAN["folder"].glob(pattern)), _PLAN["trials"]


def interrupted_line() -> str:
    done, total = saved_trials()
    if total == 0:
        return "interrupted before any trial started"
    return f"interrupted; {done} of {total} trials saved, rerun to resume"


def _folder_ok(key: str, folder: str | Path) -> None:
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

    _config.validate(cfg)
    _world_matches_choice(cfg)
    _keyed(cfg, ("vision",), Vision, **cfg.vision)
    if model:
        build_model(cfg, int(cfg.vision.size * cfg.vision.field_width), cfg.seed)
    names = [("route.name", cfg.route.name)]
    if cfg.route.get("train_name") is not None:
        names.append(("route.train_name", cfg.route.train_name))
    for key, name in names:
        _route_name(name, key)
    if cfg.route.name in ROUTES:          # a planned route is checked when it is planned
        _scaled_route(cfg, cfg.physics.control_dt)
    if cfg.cache_dir not in (None, ""):
        _folder_ok("cache_dir", cfg.cache_dir)
    if folder_key is not None:
        folder = OmegaConf.select(cfg, f"hydra.{folder_key}")
        _folder_ok(f"hydra.{folder_key}", folder)
        if folder_key == "run.dir" and Path(folder).is_dir():
            res.check_layout(folder)        # trials/ a folder, trials.csv a file, ...


def _world_matches_choice(cfg: DictConfig) -> None:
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


def _route_name(name: str, key: str) -> None:
    from mbnav.nav import ROUTES
    from mbnav.nav.planner import WAYPOINT_ROUTES

    if name not in ROUTES and name not in WAYPOINT_ROUTES:
        raise fail(key, name, f"a scripted route ({', '.join(sorted(ROUTES))}) or a planned "
                   f"one ({', '.join(sorted(set(WAYPOINT_ROUTES) - set(ROUTES)))})",
                   as_typed=True)


class CheckFirst(Callback):
    """Hydra callback (``hydra.callbacks`` in conf/config.yaml): :func:`check_first` on a single
    run's config before Hydra makes its folder, so a refused run leaves no folder behind (a
    sweep's jobs are checked by the ``grids`` sweeper before any starts). Hydra turns an
    exception of a callback into a warning, so the refusal is printed here and ends the
    process (SystemExit 2); with HYDRA_FULL_ERROR=1 the check is left to :func:`run`."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        if _FULL_ERROR:
            return
        try:
            check_first(config, "run.dir")
        except ValueError as err:
            if not is_bad_input(err):
                raise
            print(f"mbnav.run: error: {one_line(err)}", file=sys.stderr)
            raise SystemExit(2) from None


class SweepTable(Callback):
    """Hydra callback (``hydra.callbacks`` in conf/config.yaml): after a multirun, print one
    success table over every run folder in ``hydra.sweep.dir`` (mbnav.analysis), then one line
    for each job that failed (:data:`SWEEP_FAILURES`)."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from mbnav.analysis import load_results, success_table

        sweep = Path(config.hydra.sweep.dir)
        lines = []
        try:
            df = load_results(sweep)
        except ValueError:       # nothing finished
            df = None
        if df is not None:
            by = [c for c in ("model", "encoder.n_kc") if c in df.columns]
            by += [c for c in _TABLE_KEYS if c in df.columns and df[c].nunique(dropna=False) > 1]
            table = success_table(df, by=by)
            if "encoder.n_kc" in table:       # NaN for perfect memory made it float
                table["encoder.n_kc"] = table["encoder.n_kc"].astype("Int64")
            lines.append(f"\n{len(table)} configurations, {len(df)} trials in {sweep}:\n"
                         + table.to_string(index=False, float_format=lambda x: f"{x:.3g}"))
        if SWEEP_FAILURES:
            lines.append(f"{len(SWEEP_FAILURES)} job(s) failed:")
            lines += [f"  FAILED {' '.join(o)}: {msg}" for o, msg in SWEEP_FAILURES]
        if lines:
            print("\n".join(lines), flush=True)


def _to_log_file(text: str) -> None:
    """``text`` into the job's log file (Hydra's ``<job>.log``, e.g. run.log) only: the console
    has it already."""
    record = log.makeRecord(log.name, logging.INFO, __file__, 0, text, None, None)
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.FileHandler):
            handler.handle(record)


def _drop_if_fresh(folder: Path) -> None:
    """Remove a run folder that holds only what Hydra wrote before the run was refused."""
    import shutil

    try:
        entries = {p.name for p in folder.iterdir()}
        log_file = folder / "run.log"
        if entries <= {".hydra", "run.log"} and (not log_file.exists()
                                                  or log_file.stat().st_size == 0):
            shutil.rmtree(folder)
    except OSError:
        pass


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> dict:
    """Hydra entry point: :func:`run` on the composed config, then the summary table."""
    worker = exit_with_parent()
    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    logging.captureWarnings(True)            # warnings into run.log too
    if not multirun:
        plan(Path(hc.runtime.output_dir), cfg.trials)
    try:
        out = run(cfg)
    except KeyboardInterrupt:
        if worker:               # a sweep's job in its own process: the launcher says it
            os._exit(130)
        raise
    except ValueError as err:
        if _FULL_ERROR or not is_bad_input(err) or multirun:
            raise                                   # a bug, or multirun: the sweep reports it
        _drop_if_fresh(Path(hc.runtime.output_dir))
        print(f"mbnav.run: error: {one_line(err)}", file=sys.stderr)   # one line, no traceback
        raise SystemExit(2) from None
    text = res.format_summary(out["summary"], _title(out["run_dir"]))
    print(text, flush=True)
    _to_log_file("\n" + text)
    return out["summary"]


_FULL_ERROR = False   # set by cli() when the user asked for tracebacks (HYDRA_FULL_ERROR=1)


class Interrupted(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that both end the same way."""

    signum = signal.SIGTERM


def _on_sigterm(signum, frame) -> None:
    raise Interrupted()


def _close_progress_bars() -> None:
    for bar in list(getattr(tqdm, "_instances", ())):
        try:
            bar.close()
        except Exception:   # a bar half torn down by the interrupt
            pass


_TRACKER_WARNING = "ignore:resource_tracker:UserWarning"


def cli(argv: list[str] | None = None) -> int:
    """``python -m mbnav.run`` with bad input reported as one line (HYDRA_FULL_ERROR=1: raw),
    Ctrl-C (or SIGTERM) as one line and exit status 130 (143), a failed sweep job as one line
    in the sweep's table and exit status 1."""
    global _FULL_ERROR
    _FULL_ERROR = os.environ.get("HYDRA_FULL_ERROR") == "1"
    os.environ["HYDRA_FULL_ERROR"] = "1"       # Hydra re-raises; we print the short form
    mark_launcher()
    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    if "--version" in sys.argv[1:]:
        from mbnav import __version__

        print(f"mbnav {__version__}", flush=True)      # then Hydra prints its own and exits
    _PLAN.clear()
    SWEEP_FAILURES.clear()
    # The resource tracker that joblib's loky starts (a process of its own, with this process's
    # -W options) warns about the semaphores of workers killed by an interrupt, then removes
    # them: the warning says nothing the interrupt line does not.
    if _TRACKER_WARNING not in sys.warnoptions:
        sys.warnoptions.append(_TRACKER_WARNING)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        main()
    except KeyboardInterrupt as err:
        if _FULL_ERROR:
            raise
        if argv is None:     # the command itself: what is on disk now is all that is saved
            stop_descendants()
        _close_progress_bars()
        sys.stdout.flush()
        lead = "\n" if _PLAN.get("sweep") else ""    # the jobs' progress bars end in no newline
        print(f"{lead}mbnav.run: {interrupted_line()}", file=sys.stderr, flush=True)
        _to_log_file(interrupted_line())
        code = 128 + int(getattr(err, "signum", signal.SIGINT))
        if argv is None:      # the command itself: end now. Tearing down what the interrupted
            logging.shutdown()   # launcher holds (submitit's job objects, torch) can take
            os._exit(code)       # seconds; its workers are gone, every file is whole
        return code
    except Exception as err:
        if _FULL_ERROR or not is_bad_input(err):
            raise
        print(f"mbnav.run: error: {one_line(err, sys.argv[1:])}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 1 if SWEEP_FAILURES else 0


# In a sweep's job process (joblib, submitit), watch the launcher from the moment the job's
# function is unpickled, not only once its config is composed.
exit_with_parent()


if __name__ == "__main__":
    # ``python -m mbnav.run`` runs this file as ``__main__``; the sweeper and the callbacks use
    # the module ``mbnav.run``, so run that module's cli to share its state (failures, plan).
    from mbnav.run import cli as _cli

    sys.exit(_cli())
