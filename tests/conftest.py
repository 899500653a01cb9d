"""Shared fixtures.

``texture_cache`` (autouse): textured worlds cache their atlases in the session's temporary folder.
``tiny_results``: a real results folder made once per session by ``mbnav.experiment.run`` (real
PyBullet, real torch models, real Hydra composition): five configurations × 3 short trials,
laid out like a multirun folder (``<root>/0 … <root>/4``). Analysis, report and notebook tests
read it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

# Grid of the tiny multirun: (overrides, trials). Trials are cut to 10 s (about a third of the
# route) to keep the session fast; the analysis does not care whether they succeed.
TINY_GRID = [
    (["encoder=perfect"], 3),
    (["encoder=flyhash", "encoder.n_kc=300", "encoder.kappa=0.1"], 3),
    (["encoder=flyhash", "encoder.n_kc=1200", "encoder.kappa=0.1"], 3),
    (["encoder=flyhash", "encoder.n_kc=300", "encoder.kappa=0.1", "readout=mbon"], 3),
    (["encoder=lsh", "encoder.n_kc=300"], 3),
]
TINY_COMMON = ["seed=0", "trial.duration=10.0"]


def build_tiny_results(base: Path) -> Path:
    """Run TINY_GRID with mbnav.experiment.run into ``base/multi/<i>``; reuse it if complete."""
    root = base / "multi"
    if (root / "COMPLETE").is_file():
        return root
    from hydra import compose, initialize_config_dir

    from mbnav.experiment import CONF_DIR, run

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for i, (overrides, trials) in enumerate(TINY_GRID):
            cfg = compose("config", overrides=[*overrides, *TINY_COMMON, f"trials={trials}",
                                               f"cache_dir={base / 'cache'}"])
            run(cfg, run_dir=root / str(i))
    (root / "COMPLETE").write_text("done\n")
    return root


@pytest.fixture(scope="session")
def tiny_results(tmp_path_factory) -> Path:
    return build_tiny_results(tmp_path_factory.getbasetemp() / "mbnav_tiny")


@pytest.fixture(scope="session", autouse=True)
def texture_cache(tmp_path_factory):
    """Textured worlds cache their atlases in a session folder, not the user's ~/.cache (the
    subprocesses that tests start inherit it)."""
    import os

    old = os.environ.get("MBNAV_TEXTURE_CACHE")
    os.environ["MBNAV_TEXTURE_CACHE"] = str(tmp_path_factory.getbasetemp() / "textures")
    yield
    if old is None:
        os.environ.pop("MBNAV_TEXTURE_CACHE", None)
    else:
        os.environ["MBNAV_TEXTURE_CACHE"] = old
