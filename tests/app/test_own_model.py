"""A model of one's own through ``python -m mbnav.run``: the shipped example (docs/examples/) by
``_target_`` and from its own config folder (a single run and a 2-job ``-m`` sweep), and the
one-line errors for classes that do not fit."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest
import torch
from omegaconf import OmegaConf

from mbnav.analysis import load_results
from mbnav.config import validate
from mbnav.experiment import CONF_DIR, build_model, compose

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
# A short trial in the flat apartment: a run takes seconds, most of it start-up and training.
TINY = ["route=living", "world=apartment", "trials=1", "trial.duration=2", "figures=false"]


def _user_folder(tmp_path: Path) -> Path:
    """A fresh folder holding a copy of docs/examples (mymodel.py and conf/), as a user has it."""
    folder = tmp_path / "user"
    shutil.copytree(EXAMPLES, folder)
    return folder


def _cli(args, cwd, timeout=300):
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "PYTHONPATH")}
    return subprocess.run([sys.executable, "-m", "mbnav.run", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def mymodel(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    import mymodel

    return mymodel


@pytest.fixture
def broken(tmp_path, monkeypatch):
    """A module ``broken_models`` of classes that do not fit, importable for this test."""
    (tmp_path / "broken_models.py").write_text(textwrap.dedent("""
        import torch
        from torch import nn

        class NoWidth(nn.Module):                 # no n_out, binary, kappa, weight_bits
            def __init__(self, n_pn):
                super().__init__()
                self.n_pn = n_pn
            def forward(self, x):
                return torch.as_tensor(x).float()

        class FlatCodes(nn.Module):               # a batch in, one code out
            binary, kappa = False, None
            def __init__(self, n_pn):
                super().__init__()
                self.n_pn = self.n_out = n_pn
            def forward(self, x):
                return torch.as_tensor(x).float().mean(0)
            def weight_bits(self):
                return 0

        class Needs:                              # n_out has no default
            def __init__(self, n_pn, n_out):
                pass

        class Raises:
            def __init__(self, n_pn):
                raise TypeError("needs a GPU build of torch")

        class NoNovelty:                          # a readout without novelty()
            n_learned = 0
            def __init__(self, k=2): ...
            def learn(self, codes): ...
            def reset(self): ...
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("broken_models", None)
    yield
    sys.modules.pop("broken_models", None)


def test_example_classes_fill_the_run_time_sizes(mymodel):
    """``encoder._target_`` on top of encoder=perfect: n_pn and the trial's seed reach the
    constructor although the perfect option has no seed key; the readout is the example's too."""
    cfg = compose(["encoder=perfect", "encoder._target_=mymodel.RandomProjection",
                   "+encoder.n_kc=300", "~readout",
                   "+readout={_target_: mymodel.MeanOfNearest, k: 3}"])
    validate(cfg)
    mb = build_model(cfg, 726, seed=7)
    assert isinstance(mb.encoder, mymodel.RandomProjection) and mb.encoder.n_out == 300
    assert torch.equal(mb.encoder.w, mymodel.RandomProjection(726, 300, seed=7).w)
    assert not torch.equal(mb.encoder.w, build_model(cfg, 726, seed=8).encoder.w)
    assert isinstance(mb.readout, mymodel.MeanOfNearest) and mb.readout.k == 3
    views = torch.randint(0, 256, (4, 726), dtype=torch.uint8, generator=torch.Generator()
                          .manual_seed(0)).numpy()
    mb.learn(views)
    assert mb.size_bits()["memory"] == 4 * 300                  # 4 stored bool codes
    d = mb.novelty(views)                 # each view: itself (0) and its next two neighbours
    assert d.shape == (4,) and (d > 0).all()
    mb.readout.k = 1
    assert (mb.novelty(views) == 0).all()


def test_example_by_target_through_the_cli(tmp_path):
    user = _user_folder(tmp_path)
    p = _cli(["encoder=perfect", "encoder._target_=mymodel.RandomProjection",
              "+encoder.n_kc=300", *TINY, "hydra.run.dir=run"], cwd=user)
    assert p.returncode == 0, p.stderr[-3000:]
    df = pd.read_csv(user / "run" / "trials.csv")
    assert df["encoder._target_"].tolist() == ["mymodel.RandomProjection"]
    assert df["memory_bits"].iloc[0] == df["n_views"].iloc[0] * 300    # stored bool codes
    assert "success rate" in p.stdout


def _sweep(user: Path, launcher: list[str]):
    p = _cli(["-m", "hydra.searchpath=[file://conf]", "encoder=random_projection",
              "encoder.n_kc=250,500", "readout=nearest", *TINY, "hydra.sweep.dir=sweep",
              *launcher], cwd=user)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    df = load_results(user / "sweep")
    assert sorted(df["encoder.n_kc"]) == [250, 500]
    assert set(df["encoder._target_"]) == {"mymodel.RandomProjection"}
    assert set(df["readout._target_"]) == {"mymodel.MeanOfNearest"}
    assert (df["readout.k"] == 2).all()
    assert "2 configurations, 2 trials in" in p.stdout
    return p


def test_example_two_job_sweep_from_its_config_folder(tmp_path):
    """The example's conf/ on Hydra's search path: encoder=random_projection, readout=nearest."""
    _sweep(_user_folder(tmp_path), ["hydra/launcher=basic"])


@pytest.mark.slow
def test_example_two_job_sweep_on_joblib(tmp_path):
    """The same sweep on the default launcher: its worker processes import mymodel too."""
    p = _sweep(_user_folder(tmp_path), ["hydra.launcher.n_jobs=2"])
    assert "Joblib.Parallel" in p.stdout + p.stderr


def test_example_experiment_extends_the_paper_grid():
    """docs/examples/conf/experiment/fig3_mine.yaml keeps paper_fig3's grids and adds one."""
    mine = OmegaConf.load(EXAMPLES / "conf" / "experiment" / "fig3_mine.yaml")
    paper = OmegaConf.load(Path(CONF_DIR) / "experiment" / "paper_fig3.yaml")
    assert mine.hydra.sweeper.grids[:-1] == paper.hydra.sweeper.grids
    assert mine.hydra.sweeper.grids[-1].encoder == "random_projection"
    assert mine.trials == paper.trials and mine.defaults == paper.defaults


def test_a_broken_class_is_one_line_through_the_cli(tmp_path, broken):
    (tmp_path / "work").mkdir()
    shutil.copy(tmp_path / "broken_models.py", tmp_path / "work")
    p = _cli(["encoder=perfect", "encoder._target_=broken_models.NoWidth", *TINY],
             cwd=tmp_path / "work")
    assert p.returncode == 2, p.stderr[-3000:]
    assert p.stderr.strip().splitlines() == [
        "mbnav.run: error: encoder._target_=broken_models.NoWidth is invalid: must provide "
        "n_out (int: code width), binary (bool), kappa (float or None), weight_bits() -> int "
        "(NoWidth has not; the Encoder protocol: mbnav.models.protocols, docs/own_model.md)"]


@pytest.mark.parametrize("overrides,match", [
    (["encoder._target_=broken_models.FlatCodes"],
     r"^encoder\._target_=broken_models\.FlatCodes is invalid: must have forward\(x\) -> a torch "
     r"tensor \(B, n_out\) of a float dtype: for x = 2 uint8 views \(2, 726\) it gave \(726,\) "
     r"torch\.float32, not \(2, 726\)"),
    (["encoder._target_=broken_models.Raises"],
     r"^encoder\._target_=broken_models\.Raises is invalid: must be constructible from the "
     r"encoder keys \(n_pn=726\): it raised TypeError: needs a GPU build of torch"),
    (["~readout", "+readout={_target_: broken_models.NoNovelty}"],
     r"^readout\._target_=broken_models\.NoNovelty is invalid: must provide novelty\(codes\) -> "
     r"\(B,\) float32, size_bits\(\) -> int, check_encoder\(encoder\), entropy_bound_bits"),
])
def test_a_class_that_does_not_fit_is_named_when_built(broken, overrides, match):
    cfg = compose(["encoder=perfect", *overrides])
    validate(cfg)
    with pytest.raises(ValueError, match=match) as err:
        build_model(cfg, 726, seed=0)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("overrides,match", [
    (["encoder._target_=broken_models.Needs"],
     r"^encoder\.n_out=<unset> is invalid: must be set: broken_models\.Needs\(\) takes n_out "
     r"without a default \(add \+encoder\.n_out=\.\.\.\)$"),
    (["encoder._target_=broken_models.Needs", "+encoder.n_out=10", "+encoder.width=3"],
     r"^encoder\.width=3 is invalid: encoder has no key 'width' \(keys: n_pn, n_out\)$"),
    (["encoder._target_=no_such_module.Encoder"],
     r"^encoder\._target_=no_such_module\.Encoder is invalid: must be importable \(No module "
     r"named 'no_such_module': put the folder that holds the module on PYTHONPATH"),
    (["encoder._target_=broken_models.Nothing"],
     r"^encoder\._target_=broken_models\.Nothing is invalid: must be importable: module "
     r"broken_models has no Nothing$"),
    (["encoder._target_=Encoder"],
     r"^encoder\._target_=Encoder is invalid: must be a dotted path module\.Name"),
    (["~readout", "+readout={_target_: broken_models.NoNovelty, foo: 1}"],
     r"^readout\.foo=1 is invalid: readout has no key 'foo' \(keys: k\)$"),
    (["readout=mbon_bilateral", "+readout.foo=1"],     # a shipped readout without a dataclass
     r"^readout\.foo=1 is invalid: readout has no key 'foo' \(keys: n_kc, learning_rate\)$"),
    (["encoder._target_=mymodel.RandomProjection", "+encoder.seed=3"],
     r"^encoder\.seed=3 is invalid: must be left unset \(\?\?\?\): it is filled in at run time"),
])
def test_the_fence_checks_a_class_by_its_constructor(broken, mymodel, overrides, match):
    cfg = compose(["encoder=perfect", *overrides])
    with pytest.raises(ValueError, match=match):
        validate(cfg)
