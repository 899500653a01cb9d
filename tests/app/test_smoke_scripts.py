"""Every benchmark (benchmarks/*.py) and script (scripts/*.py) runs to the end at tiny sizes.

Each one takes ``--smoke``: the same code paths with the smallest sizes that exercise them (one
repeat, one trial, one render size). A new benchmark or script is picked up here by itself and
must document that flag in its ``--help``. Each runs from a temporary folder, so whatever it
writes (``outputs/...``) lands there.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
FILES = sorted(p for folder in ("benchmarks", "scripts") for p in (ROOT / folder).glob("*.py")
               if not p.name.startswith("_"))


def _run(path: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(path), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def test_there_are_benchmarks():
    assert any(p.parent.name == "benchmarks" for p in FILES)


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_runs_with_smoke_sizes(path, tmp_path):
    help_ = _run(path, "--help", cwd=tmp_path)
    assert help_.returncode == 0 and "--smoke" in help_.stdout, (
        f"{path.relative_to(ROOT)} must take --smoke (tiny sizes)")
    out = _run(path, "--smoke", cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    assert out.stdout.strip(), "prints its results"
