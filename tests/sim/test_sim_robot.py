"""Differential drive: commanded (v, ω) reached within 10% on a flat floor (measured after 1 s)."""

import numpy as np
import pytest

from mbnav.sim import Simulation


@pytest.fixture(scope="module")
def sim():
    s = Simulation(0, world="empty")
    yield s
    s.close()


@pytest.mark.parametrize("v, omega", [(0.2, 0.0), (0.414, 0.0), (0.166, 0.5), (0.166, -0.5),
                                      (0.1, 1.0), (0.0, 1.0), (0.0, -0.5), (0.33, 0.6)])
def test_commanded_speed_is_reached(sim, v, omega):
    sim.reset(0.0, 0.0, 0.3)
    for _ in range(10):
        sim.step(v, omega)
    poses = [sim.pose()]
    for _ in range(20):
        sim.step(v, omega)
        poses.append(sim.pose())
    poses = np.array(poses)
    duration = 2.0
    speed = np.hypot(*np.diff(poses[:, :2], axis=0).T).sum() / duration
    yaw_rate = (np.unwrap(poses[:, 2])[-1] - poses[0, 2]) / duration
    assert speed == pytest.approx(v, rel=0.10, abs=0.01)
    assert yaw_rate == pytest.approx(omega, rel=0.10, abs=0.01)


def test_wheel_speeds_formula(sim):
    ul, ur = sim.robot.wheel_speeds(0.3, 0.5)
    assert ul == pytest.approx((0.3 - 0.5 * 0.372 / 2) / 0.0613)
    assert ur == pytest.approx((0.3 + 0.5 * 0.372 / 2) / 0.0613)


def test_packaged_urdf_matches_the_generator():
    from pathlib import Path

    import mbnav
    from mbnav.sim.robot import urdf_text

    packaged = Path(mbnav.__file__).parent / "assets" / "freight.urdf"
    assert packaged.read_text() == urdf_text(visual=True)  # regenerate with urdf_text() if not
