"""The bad-input matrix: every numeric key of every schema with NaN, ±inf, −1, 0 and a huge value.

Each case either runs correctly (exit 0, every number in trials.csv, summary.json and the trial
files finite, strict JSON) or is refused with exactly one line naming that key (exit 2). The
default suite drives the validation layer and :func:`mbnav.run.run` in-process with one short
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
from mbnav.cli_errors import is_bad_input, one_line
from mbnav.io import read_json
from mbnav.run import CONF_DIR, run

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
        if group in ("encoder", "readout"):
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
