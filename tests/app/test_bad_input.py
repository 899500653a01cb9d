"""The bad-input matrix: every numeric key of every schema with NaN, ±inf, −1, 0 and a huge value.

Each case either runs correctly (exit 0, every number in trials.csv, summary.json and the trial
files finite, strict JSON) or is refused with exactly one line naming that key (exit 2). The
default suite drives the validation layer and :func:`mbnav.experiment.run` in-process with one short
trial; ``-m slow`` repeats every case through ``python -m mbnav.run`` in a subprocess.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import typing
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from mbnav import config
from mbnav.config.errors import is_bad_input, one_line
from mbnav.experiment import CONF_DIR, run
from mbnav.io import read_json

BASE = ["route=living", "encoder.n_kc=300", "trials=1", "figures=false", "trial.duration=0.5"]
VALUES = ("nan", "inf", "-inf", "-1", "0", "huge")
_NUMERIC = (int, float, int | None, float | None)


def _numeric_fields(cls) -> list[str]:
    return [k for k, t in typing.get_type_hints(cls).items() if t in _NUMERIC]


def numeric_keys() -> list[tuple[tuple[str, ...], str, bool]]:
    """(group choice overrides, key, is_int) for every numeric field of every schema."""
    hints = typing.get_type_hints(config.Config)
    out = [((), k, hints[k] is int) for k in _numeric_fields(config.Config)]
    for section, hint in hints.items():
        if isinstance(hint, type) and hasattr(hint, "__dataclass_fields__"):
            types = typing.get_type_hints(hint)
            out += [((), f"{section}.{k}", types[k] is int) for k in _numeric_fields(hint)]
    for group, name, cls in config.OPTIONS:
        if group in ("encoder", "readout", "steering"):
            types = typing.get_type_hints(cls)
            out += [((f"{group}={name}",), f"{group}.{k}", types[k] is int)
                    for k in _numeric_fields(cls)]
    return out


CASES = [(choice, key, value if value != "huge" else ("1000000000000" if is_int else "1e12"))
         for choice, key, is_int in numeric_keys() for value in VALUES]
IDS = [" ".join([*c, f"{k}={v}"]) for c, k, v in CASES]


def overrides(choice, key, value, cache) -> list[str]:
    perfect = choice == ("encoder=perfect",)              # it has no n_kc
    base = [o for o in BASE if o.split("=")[0] != key
            and not (perfect and o.startswith("encoder.n_kc"))]
    return [*choice, *base, f"cache_dir={cache}", f"{key}={value}"]


def assert_finite_results(run_dir: Path) -> None:
    """Every number the run wrote is finite, and every JSON file is strict."""
    summary = read_json(run_dir / "summary.json")
    for k, v in summary.items():
        assert not (isinstance(v, float) and not math.isfinite(v)), (k, v)
    for f in (run_dir / "trials").glob("*.json"):
        row = read_json(f)
        assert all(math.isfinite(v) for v in row.values() if isinstance(v, float)), f
    df = pd.read_csv(run_dir / "trials.csv")
    numbers = df.select_dtypes("number")
    assert numbers.apply(lambda c: c.dropna().map(math.isfinite).all()).all()
    assert len(df) >= 1 and df["steps"].min() >= 1


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("bad_input_cache")


def test_matrix_covers_every_numeric_key():
    keys = {k for _, k, _ in numeric_keys()}
    assert {"steering.alpha", "noise.motor", "trial.success_radius", "trial.v_test",
            "trial.duration", "encoder.kappa", "encoder.n_kc", "camera.render_size",
            "physics.physics_dt", "readout.learning_rate"} <= keys
    assert len(CASES) == 6 * len(numeric_keys()) and len(CASES) >= 200


def _value(text: str):
    """The override's value as Hydra's parser reads it (int, float, nan, inf)."""
    return int(text) if text.lstrip("-").isdigit() else float(text)


def test_every_case_is_refused_in_one_line_or_runs(tmp_path, cache):
    """In-process: the fence for every case (each group choice composed once, the key set as
    Hydra would), and a real one-trial run for every distinct config it accepts."""
    refused, ran, runs = 0, 0, {}
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        composed = {}
        for n, (choice, key, value) in enumerate(CASES):
            args = overrides(choice, key, value, cache)
            if choice not in composed:
                composed[choice] = compose("config", overrides=args[:-1])
            cfg = composed[choice].copy()
            try:
                OmegaConf.update(cfg, key, _value(value), merge=True)
                text = OmegaConf.to_yaml(cfg)
                if text not in runs:
                    runs[text] = run(cfg, tmp_path / str(n))["run_dir"]
            except Exception as err:   # setting the key or running: bad input, in one line
                line = one_line(err, args)
                assert is_bad_input(err), (IDS[n], repr(err))
                assert "\n" not in line and line.startswith(f"{key}="), (IDS[n], line)
                refused += 1
                continue
            assert_finite_results(runs[text])
            ran += 1
    assert refused + ran == len(CASES)
    print(f"bad-input matrix: {len(CASES)} cases, {refused} refused in one line, {ran} ran "
          f"({len(runs)} distinct configs)")


def _cli(args, cwd):
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([sys.executable, "-m", "mbnav.run", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize("choice,key,value", CASES, ids=IDS)
def test_every_case_through_the_command_line(tmp_path, cache, choice, key, value):
    run_dir = tmp_path / "run"
    p = _cli([*overrides(choice, key, value, cache), f"hydra.run.dir={run_dir}"], tmp_path)
    if p.returncode == 0:
        assert_finite_results(run_dir)
        return
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1, p.stderr[-3000:]
    assert lines[0].startswith(f"mbnav.run: error: {key}="), lines[0]


# --- deletions, additions, typos, wrong types and odd paths -------------------------------------
#: (overrides, the key the one-line refusal names, or None: the command runs correctly). Paths
#: use the placeholders FILE (an existing file), DIR (an existing empty folder) and LINK_FILE /
#: LINK_DIR (symbolic links to them), filled in per test.
SHAPE_CASES = [
    # ~section and ~key: the run needs every section and key of the schema
    *[([f"~{s}"], s) for s in ("trial", "camera", "robot", "physics", "vision", "steering",
                               "noise", "encoder", "readout", "world", "route")],
    *[([f"~{k}"], k) for k in ("seed", "trials", "threads", "figures", "frame", "cache_dir",
                               "trial.duration", "trial.success_radius", "encoder.kappa",
                               "encoder.n_pn", "camera.render_size", "world.seed",
                               "route.train_name", "noise.motor", "hydra.run.dir")],
    # +key: a new key no schema declares, or + on a key that exists
    (["+foo=1"], "foo"), (["+trial.foo=1"], "trial.foo"), (["+encoder.foo=1"], "encoder.foo"),
    (["++foo=1"], "foo"), (["+seed=3"], "seed"), (["+camera.fov_deg=60"], "camera.fov_deg"),
    (["++seed=3"], None),                         # ++ on an existing key sets it: seed=3
    (["+trial.duration=0.5"], None),              # a null key: + sets it
    # group and key typos
    (["encoder=flyhsh"], "encoder"), (["readout=mbn"], "readout"), (["world=tusocks"], "world"),
    (["route=livng"], "route"), (["experiment=smok"], "experiment"),
    (["hydra/launcher=jobib"], "hydra/launcher"), (["encoder.kapa=0.1"], "encoder.kapa"),
    (["trial.duraton=1"], "trial.duraton"), (["tirals=3"], "tirals"),
    (["camera.fov=90"], "camera.fov"), (["route.name=livng"], "route.name"),
    (["route.train_name=livng"], "route.train_name"), (["world.name=tusocks"], "world.name"),
    (["world.name=tussocks"], "world.name"),      # a world is chosen with world=tussocks
    (["encoder=lsh", "encoder.kappa=0.1"], "encoder.kappa"),
    # wrong types
    (["trials=abc"], "trials"), (["trials=2.5"], "trials"), (["encoder.n_kc=1.5"], "encoder.n_kc"),
    (["encoder.kappa=abc"], "encoder.kappa"), (["figures=maybe"], "figures"),
    (["steering.alpha=[1,2]"], "steering.alpha"), (["trial.v_train={a:1}"], "trial.v_train"),
    (["frame=3"], "frame"), (["seed=true"], "seed"), (["noise.image=''"], "noise.image"),
    (["readout=mbon", "readout.weight_bits=abc"], "readout.weight_bits"),
    (["route.name=3"], "route.name"), (["world.seed=-0.5"], "world.seed"),
    (["vision.interpolation=bicubic"], "vision.interpolation"),
    (["figures=1"], None),                        # OmegaConf reads 1 as true
    # files where the program writes or reads folders, and folders where it writes files
    (["hydra.run.dir=FILE"], "hydra.run.dir"), (["hydra.run.dir=FILE/run"], "hydra.run.dir"),
    (["hydra.run.dir=LINK_FILE"], "hydra.run.dir"), (["hydra.run.dir=/dev/null"], "hydra.run.dir"),
    (["hydra.run.dir=RUN_TRIALS_FILE"], "hydra.run.dir"),      # its trials/ is a file
    (["hydra.run.dir=RUN_SUMMARY_DIR"], "hydra.run.dir"),      # its summary.json is a folder
    (["cache_dir=FILE"], "cache_dir"), (["cache_dir=FILE/cache"], "cache_dir"),
    (["cache_dir=LINK_FILE"], "cache_dir"),
    (["cache_dir=LINK_DIR"], None),               # a link to a folder is a folder
    (["cache_dir=null"], None),                   # no cache
    (["cache_dir=DIR"], None), (["hydra.run.dir=DIR"], None),   # existing empty folders
    # numbers that would run for ever or leave one view
    (["readout=mbon_scan", "steering.samples=100000"], "steering.samples"),
    (["readout=mbon_scan", "steering.every=0"], "steering.every"),
    (["readout=mbon_opponent", "readout.turn_deg=200"], "readout.turn_deg"),
    (["trial.snapshot_interval=20"], "trial.snapshot_interval"),
    (["encoder=perfect", "readout=mbon"], "encoder"),
]


def _paths(tmp_path: Path) -> dict[str, str]:
    file, folder = tmp_path / "a_file", tmp_path / "a_folder"
    file.write_text("not a folder")
    folder.mkdir(exist_ok=True)
    for name, target in (("link_file", file), ("link_dir", folder)):
        if not (tmp_path / name).is_symlink():
            (tmp_path / name).symlink_to(target)
    run_trials, run_summary = tmp_path / "run_trials_file", tmp_path / "run_summary_dir"
    (run_trials).mkdir(exist_ok=True)
    (run_trials / "trials").write_text("")
    (run_summary / "summary.json").mkdir(parents=True, exist_ok=True)
    return {"RUN_TRIALS_FILE": str(run_trials), "RUN_SUMMARY_DIR": str(run_summary),
            "LINK_FILE": str(tmp_path / "link_file"), "LINK_DIR": str(tmp_path / "link_dir"),
            "FILE": str(file), "DIR": str(folder)}


def _fill(args: list[str], paths: dict[str, str]) -> list[str]:
    out = []
    for arg in args:
        for name, path in paths.items():     # longest names first: RUN_..., LINK_..., FILE
            arg = arg.replace(f"={name}", f"={path}")
        out.append(arg)
    return out


SHAPE_IDS = [" ".join(a) for a, _ in SHAPE_CASES]


def _shape_overrides(args, cache, run_dir) -> list[str]:
    base = [o for o in BASE if not any(a.lstrip("+~").split("=")[0] == o.split("=")[0]
                                       or a.lstrip("+~").split("=")[0] == o.split(".")[0]
                                       for a in args)]
    if any(a.startswith("encoder=perfect") for a in args):
        base = [o for o in base if not o.startswith("encoder.n_kc")]
    given = {a.lstrip("+~").split("=")[0] for a in args}
    extra = [] if "cache_dir" in given else [f"cache_dir={cache}"]
    extra += [] if "hydra.run.dir" in given else [f"hydra.run.dir={run_dir}"]
    return [*base, *extra, *args]


def test_shape_cases_cover_each_kind():
    assert sum(a[0].startswith("~") for a, _ in SHAPE_CASES) >= 25
    assert sum(a[0].startswith("+") for a, _ in SHAPE_CASES) >= 6
    assert sum(k is None for _, k in SHAPE_CASES) >= 6 and len(SHAPE_CASES) >= 75


def test_shape_cases_in_process(tmp_path, cache):
    """Each case composed as the command line would compose it and checked as
    ``python -m mbnav.run`` checks it before it makes a folder
    (:func:`mbnav.experiment.check_first`):
    refused in one line naming the key, or accepted (the slow test below runs every accepted
    case for real)."""
    from hydra.errors import MissingConfigException

    from mbnav.experiment import check_first

    paths = _paths(tmp_path)
    refused, ran = 0, 0
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for n, (args, key) in enumerate(SHAPE_CASES):
            run_dir = tmp_path / f"run{n}"
            full = _fill(_shape_overrides(args, cache, run_dir), paths)
            try:
                cfg = compose("config", overrides=full, return_hydra_config=True)
                check_first(cfg, "run.dir")
            except Exception as err:
                line = one_line(err, full)
                assert key is not None, (SHAPE_IDS[n], line)
                assert is_bad_input(err) or isinstance(err, MissingConfigException), \
                    (SHAPE_IDS[n], repr(err))
                assert "\n" not in line and line.startswith(f"{key}="), (SHAPE_IDS[n], line)
                assert not run_dir.exists() or key == "hydra.run.dir", SHAPE_IDS[n]
                refused += 1
                continue
            assert key is None, (SHAPE_IDS[n], "accepted, expected a refusal naming", key)
            if args == ["++seed=3"]:        # one accepted case runs here; -m slow runs them all
                cfg = compose("config", overrides=full)
                assert_finite_results(run(cfg, run_dir)["run_dir"])
            ran += 1
    assert refused + ran == len(SHAPE_CASES)
    print(f"shape cases: {len(SHAPE_CASES)}, {refused} refused in one line, {ran} accepted")


@pytest.mark.slow
@pytest.mark.parametrize("args,key", SHAPE_CASES, ids=SHAPE_IDS)
def test_shape_cases_through_the_command_line(tmp_path, cache, args, key):
    """The same cases through ``python -m mbnav.run``: exit 2 with one line naming the key and
    no run folder left behind, or exit 0 with finite results."""
    paths = _paths(tmp_path)
    run_dir = tmp_path / "run"
    full = _fill(_shape_overrides(args, cache, run_dir), paths)
    p = _cli(full, tmp_path)
    if key is None:
        assert p.returncode == 0, p.stderr[-3000:]
        given = [a.split("=", 1)[1] for a in full if a.startswith("hydra.run.dir=")]
        assert_finite_results(Path(given[-1]))
        return
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1, p.stderr[-3000:]
    assert lines[0].startswith(f"mbnav.run: error: {key}="), lines[0]
    assert not run_dir.exists()                                  # no folder left behind
    if key != "hydra.run.dir":
        assert not (tmp_path / "outputs").exists()


SWEEP_CASES = [
    (["encoder.n_kc=300,-1"], "encoder.n_kc"),
    (["hydra.launcher.n_jobs=0"], "hydra.launcher.n_jobs"),
    (["route.name=living,livng"], "route.name"),
    (["encoder=flyhash,perfect", "readout=mbon"], "encoder"),
    (["hydra.sweep.dir=FILE"], "hydra.sweep.dir"),
    (["trials=1,abc"], "trials"),
]


@pytest.mark.parametrize("args,key", SWEEP_CASES, ids=[" ".join(a) for a, _ in SWEEP_CASES])
def test_a_bad_value_in_a_sweep_is_one_line_and_no_job_starts(tmp_path, args, key):
    paths = _paths(tmp_path)
    sweep = tmp_path / "sweep"
    given = [a.split("=")[0] for a in args]
    folder = [] if "hydra.sweep.dir" in given else [f"hydra.sweep.dir={sweep}"]
    base = [o for o in ("trials=1", "route=living") if o.split("=")[0] not in given]
    p = _cli(["-m", *_fill(args, paths), *folder, *base], tmp_path)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1, (p.stdout + p.stderr)[-3000:]
    assert lines[0].startswith(f"mbnav.run: error: {key}="), lines[0]
    assert "Launching" not in p.stdout and not sweep.exists()      # no job started


@pytest.mark.slow
def test_a_job_failing_at_run_time_is_one_line_under_the_table(tmp_path, cache):
    """A planned route is planned when its job runs: on the apartment, tussock_east's waypoints
    lie in a wall. The other job's table still prints; the sweep exits 1."""
    sweep = tmp_path / "sweep"
    p = _cli(["-m", "route.name=living,tussock_east", *BASE[1:], f"cache_dir={cache}",
              f"hydra.sweep.dir={sweep}"], tmp_path)
    assert p.returncode == 1, (p.stdout + p.stderr)[-3000:]
    assert "Traceback" not in p.stderr and "Error executing job" not in p.stderr
    assert "1 configurations, 1 trials in" in p.stdout
    failed = [ln for ln in p.stdout.splitlines() if ln.strip().startswith("FAILED")]
    assert len(failed) == 1 and "route.name=tussock_east is invalid: must be a route that " \
        "can be planned on world.name=apartment_textured" in failed[0], p.stdout


def test_version(tmp_path):
    from mbnav import __version__

    p = _cli(["--version"], tmp_path)
    assert p.returncode == 0 and p.stdout.splitlines()[0] == f"mbnav {__version__}"
