"""Bad input to ``python -m mbnav.run``: non-zero exit and one line naming key, value, allowed."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

CASES = [
    (["encoder=foo"], "encoder=foo is invalid: must be one of flyhash, lsh, perfect"),
    (["readout=bar"], "readout=bar is invalid: must be one of infomax, mbon, mbon_bilateral, "
                      "mbon_graded, mbon_opponent, mbon_scan, memory"),
    (["experiment=nope"], "experiment=nope is invalid: must be one of authors_pipeline, "
                          "controls, infomax_grid, ladder, memory_vs_mbon, noise_neural, "
                          "noise_physical, noise_probe, noise_visual, paper_fig3, readouts, "
                          "smoke"),
    (["encoder.kappa=1.5"], "encoder.kappa=1.5 is invalid: must be a finite number in (0, 1)"),
    (["encoder.kappa=0"], "encoder.kappa=0.0 is invalid: must be a finite number in (0, 1)"),
    (["encoder.n_kc=0"], "encoder.n_kc=0 is invalid: must be an integer in [1, "),
    (["trials=0"], "trials=0 is invalid: must be an integer in [1, 100000]"),
    (["encoder.n_kc=abc"], "encoder.n_kc=abc is invalid: must be an integer"),
    (["trials=1.5"], "trials=1.5 is invalid: must be an integer"),
    (["encoder=lsh", "encoder.kappa=0.1"], "encoder.kappa=0.1 is invalid: encoder has no key"),
    (["+foo=1"], "foo=1 is invalid: the config has no key 'foo'"),
    (["encoder.n_kc=1000000000"], "encoder.n_kc=1000000000 is invalid: must be small enough for "
                                  "memory: the model would need about"),
    (["-m", "encoder=flyhash,foo"], "encoder=foo is invalid: must be one of"),
    (["world=garden"], "world=garden is invalid: must be one of apartment, apartment_textured"),
    (["world.name=garden"], "world.name='garden' is invalid: must be one of apartment, "),
    (["world=apartment_textured", "world.texture_contrast=-1"],
     "world.texture_contrast=-1.0 is invalid: must be a finite number in [0, 3]"),
    (["world=apartment_textured", "world.texel_size=1"],
     "world.texel_size=1.0 is invalid: must be a finite number in [0.005, 0.2] (m)"),
    (["-m", "encoder.kappa=0.1,2"], "encoder.kappa=2.0 is invalid: must be a finite number in "
                                    "(0, 1)"),
]


def _cli(args, cwd):
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([sys.executable, "-m", "mbnav.run", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def _one_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


@pytest.mark.parametrize("args,message", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_is_one_clear_line(tmp_path, args, message):
    folder = "hydra.sweep.dir" if "-m" in args else "hydra.run.dir"
    p = _cli([*args, f"{folder}={tmp_path / 'out'}"], tmp_path)
    assert p.returncode != 0
    line = _one_line(p.stderr)
    assert line.startswith("mbnav.run: error: ") and message in line, line
    assert not (tmp_path / "out" / "trials").exists()          # nothing ran


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    p = _cli([f"hydra.run.dir={blocker / 'run'}"], tmp_path)
    assert p.returncode != 0
    line = _one_line(p.stderr)
    assert f"hydra.run.dir={blocker / 'run'} is invalid: must be a folder that can be written" \
        in line


def test_full_error_still_available(tmp_path):
    env = {**os.environ, "HYDRA_FULL_ERROR": "1"}
    p = subprocess.run([sys.executable, "-m", "mbnav.run", "encoder=foo"], cwd=tmp_path,
                       env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "Traceback" in p.stderr


def test_only_bad_input_loses_its_traceback():
    from hydra.errors import ConfigCompositionException

    from mbnav.config.errors import is_bad_input

    assert is_bad_input(ValueError("encoder.kappa=2.0 is invalid: must be in (0, 1)"))
    assert is_bad_input(ConfigCompositionException("Error merging override trials=x"))
    assert not is_bad_input(ValueError("operands could not be broadcast together"))
    assert not is_bad_input(KeyError("x")) and not is_bad_input(ZeroDivisionError())
