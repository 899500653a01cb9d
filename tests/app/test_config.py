"""conf/: every group option composes and instantiates; types and ranges are checked."""

from __future__ import annotations

import inspect
import itertools
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import ConfigCompositionException, MissingConfigException
from omegaconf import OmegaConf

from mbnav import config as mbconfig
from mbnav.experiment import CONF_DIR, build_model, trial_params
from mbnav.models import LSH, MBON, FlyHash, MushroomBody, PerfectMemory, StoredMemory
from mbnav.nav.routes import route_names

ENCODERS = {"flyhash": FlyHash, "lsh": LSH, "perfect": PerfectMemory}
READOUTS = {"memory": StoredMemory, "mbon": MBON}
ROUTE_OPTIONS = sorted(p.stem for p in (Path(CONF_DIR) / "route").glob("*.yaml"))


def make(overrides=(), hydra=False):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=list(overrides), return_hydra_config=hydra)


def test_group_options_are_the_documented_ones():
    opts = {g: sorted(p.stem for p in (Path(CONF_DIR) / g).glob("*.yaml"))
            for g in ("encoder", "readout", "steering", "world", "suite", "experiment")}
    assert opts == {"encoder": ["flyhash", "lsh", "perfect"],
                    "readout": ["infomax", "mbon", "mbon_bilateral", "mbon_graded",
                                "mbon_opponent", "mbon_scan", "memory"],
                    "steering": ["lateral", "scan"],
                    "world": ["apartment", "apartment_textured", "tussocks"],
                    "suite": ["quick", "test", "tuning"],
                    "experiment": ["authors_pipeline", "controls", "infomax_grid", "ladder",
                                   "memory_vs_mbon", "noise_neural", "noise_physical",
                                   "noise_probe", "noise_visual", "paper_fig3", "readouts",
                                   "smoke", "suite", "suite_quick", "suite_validity",
                                   "world_fitness"]}
    assert "paper" in ROUTE_OPTIONS and len(ROUTE_OPTIONS) >= 2
    for name in ROUTE_OPTIONS:                  # every route option names a real route
        assert make([f"route={name}"]).route.name in route_names()


@pytest.mark.parametrize("encoder,readout,route",
                         list(itertools.product(ENCODERS, READOUTS, ROUTE_OPTIONS)))
def test_compose_and_instantiate_every_combination(encoder, readout, route):
    small = [] if encoder == "perfect" else ["encoder.n_kc=300"]
    cfg = make([f"encoder={encoder}", f"readout={readout}", f"route={route}", *small])
    assert OmegaConf.is_missing(cfg.encoder, "n_pn")       # run-time sizes stay ???
    if (encoder, readout) == ("perfect", "mbon"):          # an MBON needs binary codes
        with pytest.raises(ValueError, match="encoder=.* is invalid: must be a binary encoder"):
            build_model(cfg, n_pn=726, seed=5)
        return
    model = build_model(cfg, n_pn=726, seed=5)
    assert isinstance(model, MushroomBody)
    assert isinstance(model.encoder, ENCODERS[encoder])
    assert isinstance(model.readout, READOUTS[readout])
    assert model.encoder.n_pn == 726
    if readout == "mbon":
        assert model.readout.n_kc == model.encoder.n_out
    # YAML keys are exactly the constructor's arguments (plus _target_)
    args = set(inspect.signature(ENCODERS[encoder]).parameters)
    assert set(cfg.encoder.keys()) - {"_target_"} == args


def test_trial_seed_gives_each_trial_its_own_projection():
    cfg = make(["encoder.n_kc=300"])
    a, b = build_model(cfg, 726, seed=0), build_model(cfg, 726, seed=1)
    x = np.random.default_rng(0).integers(0, 255, (4, 726)).astype(np.uint8)
    assert not (a.encode(x) == b.encode(x)).all()
    p = trial_params(cfg, 3, 726, 300, 0.5, 0.2)
    assert p["encoder.seed"] == cfg.seed + 3 and p["encoder.n_pn"] == 726
    assert p["trial.v_train"] == 0.5 and p["trial.v_test"] == 0.2


def test_user_keys_exist_with_documented_defaults():
    cfg = make()
    for key in ("encoder.n_kc", "encoder.kappa", "encoder.fan_in", "steering.alpha",
                "trial.v_train", "trial.v_test", "trial.success_radius", "trials", "seed",
                "world.seed"):
        assert OmegaConf.select(cfg, key, default="absent") != "absent", key
    assert make(["readout=mbon"]).readout.learning_rate == 1.0
    assert cfg.trial.v_test is None                          # = 0.4 * v_train at run time
    assert 0 < cfg.encoder.kappa < 1 and cfg.trials >= 1


@pytest.mark.parametrize("override", ["encoder.n_kc=abc", "trials=1.5", "encoder.kappa=high",
                                      "world.seed=x", "steering.alpha=fast"])
def test_types_are_checked_while_composing(override):
    with pytest.raises(ConfigCompositionException):
        make([override])


def test_unknown_option_is_a_composition_error():
    with pytest.raises(MissingConfigException):
        make(["encoder=foo"])


@pytest.mark.parametrize("override,message", [
    ("encoder.kappa=1.5", "encoder.kappa=1.5 is invalid: must be a finite number in (0, 1)"),
    ("encoder.kappa=0", "encoder.kappa=0.0 is invalid: must be a finite number in (0, 1)"),
    ("encoder.n_kc=0", "encoder.n_kc=0 is invalid: must be an integer in [1, "),
    ("trials=0", "trials=0 is invalid: must be an integer in [1, 100000]"),
    ("readout=mbon", None),
    ("steering.alpha=0", None),
    ("trial.success_radius=-1", "trial.success_radius=-1.0 is invalid: must be a finite number "
                                "in (0, 10] (m)"),
    ("frame=north", "frame='north' is invalid: must be one of ['world', 'paper']"),
    ("frame=paper", None),
    ("world=apartment", None),
    ("world.name=apartment", "world.texel_size=0.02 is invalid: must be null for "
                             "world.name=apartment, which does not take it"),
    ("world=apartment_textured", None),
    ("world.name=apartment_textured", None),
    ("world.name=garden", "world.name='garden' is invalid: must be one of apartment, "),
])
def test_validate_names_key_value_and_range(override, message):
    cfg = make([override])
    if message is None:
        mbconfig.validate(cfg)
        return
    with pytest.raises(ValueError) as err:
        mbconfig.validate(cfg)
    assert str(err.value).startswith(message)


def _jobs(overrides, cmdline=()):
    cfg = make(overrides, hydra=True)  # composing runs Hydra's plugin scan first
    from hydra_plugins.mbnav_sweeper import GridsSweeper

    sweeper = GridsSweeper(grids=OmegaConf.to_container(cfg.hydra.sweeper.grids))
    parsed = OverridesParser.create().parse_overrides([*overrides, *cmdline])
    return [job for batch in sweeper.split_arguments(parsed, None) for job in batch]


def test_paper_fig3_grid_is_valid_and_complete():
    jobs = _jobs(["experiment=paper_fig3"])
    assert len(jobs) == 3 * 8 + 8 + 1
    assert len({tuple(j) for j in jobs}) == len(jobs)
    lsh = [j for j in jobs if "encoder=lsh" in j]
    assert len(lsh) == 8 and not any("kappa" in o for j in lsh for o in j)
    perfect = [j for j in jobs if "encoder=perfect" in j]
    assert perfect == [["encoder=perfect", "experiment=paper_fig3"]]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for job in (jobs[0], jobs[23], lsh[0], lsh[-1], perfect[0]):   # ends of each grid
            cfg = compose("config", overrides=job)
            assert cfg.trials == 100
            mbconfig.validate(cfg)
    assert make(jobs[0]).encoder.kappa == 0.05 and make(lsh[-1]).encoder.n_kc == 32000


def test_command_line_narrows_every_grid():
    jobs = _jobs(["experiment=paper_fig3"], ["encoder.n_kc=1000", "trials=5"])
    assert len(jobs) == 3 + 1 + 1
    assert all("trials=5" in j for j in jobs)
    hashes = [j for j in jobs if "encoder=perfect" not in j]
    assert all("encoder.n_kc=1000" in j for j in hashes)
    perfect = [j for j in jobs if "encoder=perfect" in j]       # it has no n_kc: left alone
    assert perfect == [["encoder=perfect", "experiment=paper_fig3", "trials=5"]]


def test_authors_pipeline_grid_renders_256_and_resizes_bilinear():
    jobs = _jobs(["experiment=authors_pipeline"])
    assert len(jobs) == 4 + 4 + 1
    cfg = make(["experiment=authors_pipeline", "encoder=lsh", "encoder.n_kc=250"])
    assert cfg.camera.render_size == 256 and cfg.vision.interpolation == "linear"
    assert cfg.trials == 20


def test_ladder_grid_sweeps_image_noise_for_every_model():
    jobs = _jobs(["experiment=ladder"])
    assert len(jobs) == (3 * 4 + 4 + 1) * 4
    levels = {o for j in jobs for o in j if o.startswith("noise.image=")}
    assert levels == {f"noise.image={v}" for v in (0.0, 64.0, 128.0, 192.0)}
    for job in (jobs[0], jobs[-1]):
        mbconfig.validate(make(job))


def test_memory_vs_mbon_and_smoke_grids():
    jobs = _jobs(["experiment=memory_vs_mbon"])
    assert len(jobs) == 2 * 2 * 5
    assert {o for j in jobs for o in j if o.startswith("readout=")} == {"readout=memory",
                                                                        "readout=mbon"}
    mbon = make(next(j for j in jobs if "readout=mbon" in j))
    assert build_model(mbon, 726, 0).readout.n_kc == mbon.encoder.n_kc
    smoke = _jobs(["experiment=smoke"])
    assert len(smoke) == 2
    for job in smoke:
        cfg = make(job)
        assert cfg.trials <= 2 and cfg.encoder.n_kc <= 1000


@pytest.mark.parametrize("launcher,target", [
    (None, "JoblibLauncher"),
    ("submitit_local", "LocalLauncher"),
    ("submitit_slurm", "SlurmLauncher"),
])
def test_launchers_compose(launcher, target):
    cfg = make([] if launcher is None else [f"hydra/launcher={launcher}"], hydra=True)
    assert cfg.hydra.launcher._target_.endswith(target)
    assert cfg.hydra.sweeper._target_.endswith("GridsSweeper")
    assert cfg.hydra.job.chdir is False


@pytest.mark.parametrize("overrides,start", [
    (["+foo=1"], "foo=1 is invalid: the config has no key 'foo'"),
    (["+encoder.bar=2"], "encoder.bar=2 is invalid: encoder has no key 'bar'"),
    (["encoder.n_pn=5"], "encoder.n_pn=5 is invalid: must be left unset"),
    (["steering.alpha=inf"], "steering.alpha=inf is invalid: must be a finite number"),
    (["noise.motor=inf"], "noise.motor=inf is invalid"),
    (["trial.success_radius=inf"], "trial.success_radius=inf is invalid"),
    (["trial.v_test=inf"], "trial.v_test=inf is invalid"),
    (["trial.duration=0.01"], "trial.duration=0.01 is invalid: must be >= physics.control_dt"),
    (["encoder.kappa=0.999", "encoder.n_kc=500"],
     "encoder.kappa=0.999 is invalid: must be such that 1 <= k = round(kappa*n_kc) <= n_kc - 1"),
    (["trial.v_train=100"], "trial.v_train=100.0 is invalid"),
    (["noise.start_pose=100"], "noise.start_pose=100.0 is invalid"),
    (["vision.size=1000"], "vision.size=1000 is invalid"),
    (["vision.size=60"], "vision.size=60 is invalid: must be <= camera.render_size=48"),
    (["vision.right=20"], "vision.right=20 is invalid: must be in [0, 11]"),
    (["physics.physics_dt=0.03"], "physics.physics_dt=0.03 is invalid: must be a whole "
                                  "fraction of physics.control_dt=0.1"),
    (["trial.snapshot_interval=0.55"], "trial.snapshot_interval=0.55 is invalid: must be a "
                                       "positive multiple of physics.control_dt"),
    (["encoder.n_kc=1000000000"], "encoder.n_kc=1000000000 is invalid: must be small enough "
                                  "for memory: the model would need about"),
    (["encoder=lsh", "encoder.n_kc=100000000"], "encoder.n_kc=100000000 is invalid: must be "
                                                "small enough for memory"),
    (["camera.render_size=2000"], "camera.render_size=2000 is invalid: must be an integer in "
                                  "[33, 512]"),
    (["encoder.fan_in=1000"], "encoder.fan_in=1000.0 is invalid: must be <= N_PN"),
])
def test_fence_refuses_what_ran_silently_or_crashed(overrides, start):
    with pytest.raises(ValueError) as err:
        mbconfig.validate(make(overrides))
    assert str(err.value).startswith(start), str(err.value)
    assert "\n" not in str(err.value)


def test_defaults_live_only_in_the_yaml():
    """Every schema field is MISSING (types only); the YAML files give every value."""
    import dataclasses

    for cls in [mbconfig.Config, *(c for _, _, c in mbconfig.OPTIONS)]:
        for f in dataclasses.fields(cls):
            if f.name == "_target_" or f.default_factory is not dataclasses.MISSING:
                continue
            assert f.default == "???", (cls.__name__, f.name, f.default)
    cfg = make()
    missing = [k for k in ("encoder.n_pn", "encoder.seed")]
    flat = OmegaConf.to_container(cfg, throw_on_missing=False)
    assert all(OmegaConf.is_missing(cfg.encoder, k.split(".")[1]) for k in missing)
    assert flat["noise"]["motor"] == 0.02 and flat["trials"] == 20   # from conf/config.yaml


def test_v_train_too_fast_for_the_route_is_one_line():
    from mbnav.experiment import scaled_route

    with pytest.raises(ValueError, match=r"^trial.v_train=1.9 is invalid: must be <= .* m/s, so "
                                         r"that route=living lasts"):
        scaled_route(make(["route=living", "trial.v_train=1.9", "physics.control_dt=1.0",
                            "physics.physics_dt=0.1"]), 1.0)


def test_lsh_exact_signs_key_reaches_the_encoder():
    cfg = make(["encoder=lsh", "encoder.n_kc=300", "encoder.exact_signs=false"])
    model = build_model(cfg, n_pn=726, seed=5)
    assert isinstance(model.encoder, LSH) and not model.encoder.exact_signs
    assert build_model(make(["encoder=lsh", "encoder.n_kc=300"]), n_pn=726,
                       seed=5).encoder.exact_signs


def test_an_added_key_is_recorded_in_the_params_at_its_value():
    """encoder.exact_signs is in every LSH trial's params, at its default too (folders recorded
    before it existed resume through mbnav.experiment.config_defaults,
    tests/app/test_run_folder.py)."""
    base = ["encoder=lsh", "encoder.n_kc=300"]
    p = trial_params(make(base), 0, 726, 300, 0.5, 0.2)
    assert p["encoder.exact_signs"] is True and p["encoder.n_kc"] == 300
    p = trial_params(make([*base, "encoder.exact_signs=false"]), 0, 726, 300, 0.5, 0.2)
    assert p["encoder.exact_signs"] is False


def test_each_world_takes_its_own_default_route():
    """world=tussocks alone drives its own route (conf/world/tussocks.yaml names it); a route on
    the command line wins; the apartments keep route=paper."""
    assert make(["world=tussocks"]).route.name == "tussock_east"
    assert make(["world=tussocks", "route=tussock_north"]).route.name == "tussock_north"
    assert make(["route=living", "world=tussocks"]).route.name == "living"
    assert make([]).route.name == make(["world=apartment"]).route.name == "paper"
