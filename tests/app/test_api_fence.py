"""The fence outside Hydra: the Python API and the other command lines say one line per bad
value, naming it (``Noise``, ``steer``, ``Simulation.reset``, ``mbnav.fitness``, ``mbnav.report``),
and the PyBullet banner never adds a second line."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from mbnav.config import FENCE, check_kappa, fence
from mbnav.nav import Noise
from mbnav.nav.steering import steer

BAD = (float("nan"), float("inf"), -float("inf"), -1.0)


@pytest.mark.parametrize("key", ["motor", "image", "start_pose", "start_heading"])
@pytest.mark.parametrize("value", [*BAD, 1e12])
def test_noise_refuses_non_finite_and_out_of_range(key, value):
    with pytest.raises(ValueError, match=rf"^noise\.{key}=.* is invalid: must be a finite"):
        Noise(**{key: value})
    assert Noise(**{key: 0}) == Noise()


@pytest.mark.parametrize("args,name", [((math.nan, 1.0, 1.0), "d_left"),
                                       ((1.0, math.inf, 1.0), "d_right"),
                                       ((1.0, 2.0, math.inf), "alpha"),
                                       ((1.0, 2.0, math.nan), "alpha")])
def test_steer_refuses_non_finite_input(args, name):
    """Non-finite novelties and gains are refused; signed ones (an opponent readout's
    d_att - d_rep) are steered by, with |d_L| + |d_R| in the denominator."""
    with pytest.raises(ValueError, match=rf"^{name}=.* is invalid"):
        steer(*args)
    assert steer(1.0, 3.0, 1.0) == 0.5 and steer(0.0, 0.0, 2.0) == 0.0


def test_reset_refuses_non_finite_pose():
    from mbnav.sim import Simulation

    with Simulation(0) as sim:
        for pose, name in (((math.inf, 0.0, 0.0), "x"), ((0.0, math.nan, 0.0), "y"),
                           ((-0.2, 0.9, math.inf), "theta")):
            with pytest.raises(ValueError, match=rf"^{name}=.* is invalid: must be a finite"):
                sim.reset(*pose)


def test_kappa_must_leave_an_inactive_kc_and_says_the_range():
    with pytest.raises(ValueError, match=r"at encoder.n_kc=500, kappa in \(0.001, 0.999\)"):
        check_kappa(0.999, 500, "encoder.kappa", "encoder.n_kc")
    assert check_kappa(0.998, 500) == (0.998, 499)
    with pytest.raises(ValueError, match="no kappa works"):
        check_kappa(0.5, 1)


def test_every_fence_rule_refuses_non_finite():
    for key in FENCE:
        for value in BAD[:3]:
            with pytest.raises(ValueError, match=rf"^{key}=.* is invalid: must be "):
                fence(key, value)


def _one_line(cmd, cwd):
    p = subprocess.run([sys.executable, "-m", *cmd], cwd=cwd, capture_output=True, text=True,
                       timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1, p.stderr[-2000:]
    return lines[0]


@pytest.mark.parametrize("args,option", [
    (["--v-test", "0"], "--v-test=0.0"), (["--alpha", "nan"], "--alpha=nan"),
    (["--familiarity-poses", "-1"], "--familiarity-poses=-1"), (["--trials", "0"], "--trials=0"),
    (["--n-kc", "0"], "--n-kc=0"), (["--kappa", "2"], "--kappa=2.0"),
    (["--alpha", "-1"], "--alpha=-1.0"), (["--v-test", "-1"], "--v-test=-1.0"),
    (["--success-radius", "-1"], "--success-radius=-1.0"),
    (["--start-noise", "-1", "2"], "--start-noise=-1.0"),
    (["--world-seeds", "-1"], "--world-seeds=-1"), (["--n-kc", "500", "--kappa", "0.999"],
                                                     "--kappa=0.999"),
    (["--trials", "x"], "--trials"),
])
def test_fitness_options_are_fenced(capsys, args, option):
    from mbnav.cli.fitness import main

    with pytest.raises(SystemExit) as exit_:
        main(args)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert exit_.value.code == 2 and len(lines) == 1, lines
    assert lines[0].startswith("python -m mbnav.fitness: error: ") and option in lines[0]


def test_fitness_error_is_one_line_without_the_pybullet_banner(tmp_path):
    line = _one_line(["mbnav.fitness", "--v-test", "0"], tmp_path)
    assert line == ("python -m mbnav.fitness: error: --v-test=0.0 is invalid: must be a finite "
                    "number in (0, 2] (m/s)")


def test_report_out_under_a_file_and_garbage_files(tmp_path, tiny_results):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = _one_line(["mbnav.report", str(tiny_results), "--out", str(blocker / "r")], tmp_path)
    assert line.startswith(f"mbnav-report: error: --out={blocker / 'r'} is invalid: must be a "
                           "folder"), line
    run = tmp_path / "run"
    (run / "trials").mkdir(parents=True)
    (run / "trials.csv").write_text("garbage\n\x00\x01,,\n")
    line = _one_line(["mbnav.report", str(run), "--no-capacity"], tmp_path)
    assert f"file='{run / 'trials.csv'}' is invalid" in line, line
    (run / "trials.csv").unlink()
    (run / "trials" / "000000.json").write_text('{"trial": 0, "x": NaN')
    line = _one_line(["mbnav.report", str(run), "--no-capacity"], tmp_path)
    assert f"file='{run / 'trials' / '000000.json'}' is invalid" in line, line


def test_cache_dir_under_a_file_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = _one_line(["mbnav.run", f"cache_dir={blocker / 'cache'}", "trials=1",
                      f"hydra.run.dir={tmp_path / 'run'}"], tmp_path)
    assert line.startswith(f"mbnav.run: error: cache_dir={blocker / 'cache'} is invalid"), line


def test_steer_takes_signed_novelties():
    assert steer(-1.0, 1.0, 2.0) == pytest.approx(2.0)      # left attractive: turn left
    assert steer(1.0, -3.0, 1.0) == pytest.approx(-1.0)


def _simulation(**kwargs):
    from mbnav.sim import Simulation

    return Simulation(0, world="empty", **kwargs).close()


def _vision(**kwargs):
    from mbnav.nav import Vision

    return Vision(**kwargs)


def _textured(**kwargs):
    from mbnav.sim import make_world

    return make_world("apartment_textured", 0, **kwargs)


def _mbon(**kwargs):
    from mbnav.models import MBON

    return MBON(100, **kwargs)


def _opponent(**kwargs):
    from mbnav.models import OpponentMBON

    return OpponentMBON(100, **kwargs)


def _train(snapshot_interval):
    from mbnav.nav import train

    return train(None, None, None, snapshot_interval)   # refused before the sim is touched


#: Python API arguments that are config keys: their range is the key's FENCE rule.
API_KEYS = [
    *((_simulation, f"{s}.{k}", k) for s, ks in (
        ("physics", ("physics_dt", "control_dt")),
        ("robot", ("wheel_radius", "axle_track", "base_radius")),
        ("camera", ("render_size", "fov_deg", "camera_height"))) for k in ks),
    *((_vision, f"vision.{k}", k) for k in ("size", "blur", "field_width", "left", "middle",
                                             "right")),
    (_textured, "world.texture_contrast", "texture_contrast"),
    (_textured, "world.texel_size", "texel_size"),
    (_mbon, "readout.learning_rate", "learning_rate"), (_mbon, "readout.weight_bits",
                                                        "weight_bits"),
    (_opponent, "readout.turn_deg", "turn_deg"),
    (_opponent, "readout.repulsive_learning_rate", "repulsive_learning_rate"),
]


@pytest.mark.parametrize("make,key,name", API_KEYS, ids=[k for _, k, _ in API_KEYS])
def test_python_api_ranges_are_the_fence(make, key, name):
    """Past either end of the key's rule, or not finite, the constructor refuses the value in
    the FENCE's own words under its argument's name (no range of its own)."""
    rule = FENCE[key]
    bad = [rule.high + 1, rule.low - 1, float("nan")] if not rule.integer else \
        [int(rule.high) + 1, int(rule.low) - 1, 2.5]
    for value in bad:
        with pytest.raises(ValueError) as err:
            make(**{name: value})
        assert str(err.value) == f"{name}={value!r} is invalid: must be {rule.allowed(name)}"


def test_train_snapshot_interval_is_the_fence():
    rule = FENCE["trial.snapshot_interval"]
    with pytest.raises(ValueError) as err:
        _train(rule.high + 1)
    assert str(err.value) == f"snapshot_interval={rule.high + 1!r} is invalid: must be " \
                             f"{rule.allowed('snapshot_interval')}"
