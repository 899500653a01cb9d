"""The wheel: what it ships, that it runs from anywhere, and the NumPy floor it declares.

The slow tests build the wheel and install it into throwaway virtual environments outside the
checkout. Those environments see this interpreter's site-packages through a ``.pth`` line (put
after their own), so torch and the rest are not installed again; whatever the new environment
installs itself (the wheel, or NumPy at its floor) comes first.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")      # Python 3.11+
ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _expected_packages() -> set[str]:
    """Every folder that must ship: mbnav/**, hydra_plugins/*, and conf/** as mbnav.conf.**."""
    found = {".".join(p.relative_to(ROOT).parts) for p in (ROOT / "mbnav").rglob("*")
             if p.is_dir() and p.name != "__pycache__" and any(p.iterdir())}
    found |= {"mbnav", "hydra_plugins"}
    found |= {f"hydra_plugins.{p.parent.name}"
              for p in (ROOT / "hydra_plugins").glob("*/__init__.py")}
    found |= {".".join(("mbnav", "conf", *p.relative_to(ROOT / "conf").parts))
              for p in [ROOT / "conf", *(ROOT / "conf").rglob("*")] if p.is_dir()}
    return found


def test_every_package_and_config_group_is_listed():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert listed == _expected_packages()
    assert PYPROJECT["tool"]["setuptools"]["package-dir"] == {"mbnav.conf": "conf"}


def test_license_is_an_spdx_string():
    assert isinstance(PYPROJECT["project"]["license"], str)


def test_license_file_is_the_declared_license():
    assert PYPROJECT["project"]["license"] == "MIT"
    assert PYPROJECT["project"]["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n\nCopyright (c) 2026 the mbnav authors\n")


def test_citation_names_the_package_and_the_paper():
    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert (cff["version"], cff["license"]) == (PYPROJECT["project"]["version"], "MIT")
    paper = cff["preferred-citation"]
    assert [(a["given-names"], a["family-names"]) for a in paper["authors"]] == [
        ("Yihe", "Lu"), ("Rana", "Alkhoury Maroun"), ("Barbara", "Webb")]
    assert (paper["year"], paper["doi"]) == (2023, "10.48550/arXiv.2303.08109")
    assert paper["title"] == ("Vision-based route following by an embodied insect-inspired "
                              "sparse neural network")


def test_console_scripts_resolve():
    import importlib

    for name, target in PYPROJECT["project"]["scripts"].items():
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), name


def _venv(where: Path) -> Path:
    """A venv at ``where`` without pip that sees this interpreter's site-packages after its own."""
    venv.create(where, with_pip=False)
    py = where / "bin" / "python"
    own = subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         capture_output=True, text=True, check=True).stdout.strip()
    shared = sysconfig.get_paths()["purelib"]
    (Path(own) / "zz_shared.pth").write_text(shared + "\n")
    return py


def _pip(py: Path, *args: str) -> None:
    """Install into the venv only: --ignore-installed, so pip neither skips a package the shared
    site-packages already holds nor uninstalls it from there."""
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q",
                    "--no-deps", "--ignore-installed", *args], check=True)


def _clean_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    return {**env, "MPLBACKEND": "Agg"}


SMALL = ["encoder.n_kc=500", "trials=1", "trial.duration=3", "figures=false"]


def _check_sweep(command: list, work: Path) -> None:
    """A 1-job multirun from ``work``: Hydra must find the grids sweeper and the callback."""
    sweep = subprocess.run([*command, "-m", *SMALL, "hydra/launcher=basic",
                            "hydra.sweep.dir=sweep"], cwd=work, env=_clean_env(),
                           capture_output=True, text=True, timeout=300)
    assert sweep.returncode == 0, sweep.stderr[-2000:]
    assert "1 configurations, 1 trials" in sweep.stdout
    hydra_cfg = (work / "sweep" / "encoder.n_kc=500,trial.duration=3" / ".hydra" / "hydra.yaml")
    assert "hydra_plugins.mbnav_sweeper.GridsSweeper" in hydra_cfg.read_text()


@pytest.mark.slow
def test_editable_install_runs_a_sweep_from_another_folder(tmp_path):
    """``pip install -e .``: the package and the sweeper plugin are found outside the checkout."""
    py = _venv(tmp_path / "venv")
    _pip(py, "--no-build-isolation", "-e", str(ROOT))
    work = tmp_path / "elsewhere"
    work.mkdir()
    probe = ("import importlib; r = importlib.import_module('mbnav.experiment.compose'); "
             "print(r.__file__, r.CONF_DIR)")   # the package exports a function compose too
    where = subprocess.run([py, "-c", probe],
                           cwd=work, env=_clean_env(), capture_output=True, text=True, check=True)
    module, conf = where.stdout.split()
    assert Path(module) == ROOT / "mbnav" / "experiment" / "compose.py"
    assert Path(conf) == ROOT / "conf"
    _check_sweep([py, "-m", "mbnav.run"], work)


@pytest.mark.slow
def test_wheel_runs_the_main_command_from_another_folder(tmp_path):
    """Build the wheel, install it in a fresh venv, run a 1-trial job and a 1-job sweep from
    another folder, and ask each console script for its help."""
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "--no-build-isolation", "-w", str(tmp_path / "dist"), str(ROOT)],
                   check=True, cwd=tmp_path)
    wheel = next((tmp_path / "dist").glob("mbnav-*.whl"))
    with zipfile.ZipFile(wheel) as whl:          # the license ships beside the metadata
        licenses = [n for n in whl.namelist() if re.fullmatch(r"mbnav-[^/]+\.dist-info/"
                                                               r"licenses/LICENSE", n)]
        assert len(licenses) == 1, whl.namelist()
        assert whl.read(licenses[0]) == (ROOT / "LICENSE").read_bytes()
        meta = whl.read(next(n for n in whl.namelist() if n.endswith(".dist-info/METADATA")))
        assert b"\nLicense-Expression: MIT\n" in meta and b"\nLicense-File: LICENSE\n" in meta
    py = _venv(tmp_path / "venv")
    _pip(py, str(wheel))
    work = tmp_path / "elsewhere"
    work.mkdir()
    probe = ("import importlib; r = importlib.import_module('mbnav.experiment.compose'); "
             "print(r.__file__, r.CONF_DIR)")   # the package exports a function compose too
    where = subprocess.run([py, "-c", probe],
                           cwd=work, env=_clean_env(), capture_output=True, text=True, check=True)
    module, conf = where.stdout.split()
    assert Path(module).is_relative_to(tmp_path / "venv")
    assert Path(conf) == Path(module).parents[1] / "conf"

    out = subprocess.run([tmp_path / "venv" / "bin" / "mbnav-run", *SMALL], cwd=work,
                         env=_clean_env(), capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    run_dir = work / "outputs" / "runs" / "encoder.n_kc=500,trial.duration=3"
    assert "success rate" in out.stdout and str(run_dir.relative_to(work)) in out.stdout
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["n_trials"] == 1
    assert summary["params"]["encoder.n_kc"] == 500
    assert sorted(p.name for p in (run_dir / "trials").iterdir()) == ["000000.json", "000000.npz"]
    assert (run_dir / ".hydra" / "config.yaml").is_file()

    _check_sweep([tmp_path / "venv" / "bin" / "mbnav-run"], work)

    for script in ("mbnav-report", "mbnav-fitness", "mbnav-replay"):
        help_ = subprocess.run([tmp_path / "venv" / "bin" / script, "--help"], cwd=work,
                               env=_clean_env(), capture_output=True, text=True)
        assert help_.returncode == 0 and "usage" in help_.stdout, script


def _numpy_floor() -> str:
    spec = next(d for d in PYPROJECT["project"]["dependencies"] if re.match(r"numpy\b", d))
    floor = re.search(r">=\s*([0-9.]+)", spec)
    assert floor, f"numpy has no floor in pyproject.toml: {spec!r}"
    return floor.group(1)


FLOOR_TESTS = {"test_encoders.py", "test_mushroom_body.py", "test_readouts.py", "test_theory.py",
               "test_trial.py"}


@pytest.mark.slow
def test_model_tests_pass_on_the_declared_numpy_floor(tmp_path):
    """Install NumPy at pyproject's floor into a throwaway venv and run the model tests there."""
    floor = _numpy_floor()
    py = _venv(tmp_path / "venv")
    _pip(py, f"numpy=={floor}")
    files = sorted(str(p) for p in (ROOT / "tests").rglob("test_*.py") if p.name in FLOOR_TESTS)
    assert len(files) == len(FLOOR_TESTS)
    env = {**_clean_env(), "PYTHONPATH": str(ROOT)}
    got = subprocess.run([py, "-c", "import numpy; print(numpy.__version__)"], env=env,
                         cwd=tmp_path, capture_output=True, text=True, check=True)
    assert got.stdout.strip().startswith(floor)
    out = subprocess.run([py, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                          "--rootdir", str(ROOT), "-c", str(ROOT / "pyproject.toml"), *files],
                         env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
