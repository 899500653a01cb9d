"""Routes (geometry, scaling, validation) and trajectory metrics."""

import math

import numpy as np
import pytest

from mbnav.nav import ROUTES, V_TEST, V_TRAIN, Route, get_route, path_metrics
from mbnav.nav.metrics import project


def test_paper_route_geometry():
    r = get_route("paper")
    assert r.duration() == pytest.approx(12.0)
    assert r.speed() == pytest.approx(V_TRAIN)
    assert V_TEST == pytest.approx(0.4 * V_TRAIN)
    x, y, th = r.end_pose()
    assert (x, y) == pytest.approx((-2.85, -1.60), abs=1e-6)
    assert math.hypot(x - r.start[0], y - r.start[1]) >= 3.0
    assert set(ROUTES) >= {"paper", "living"}


def test_scaled_keeps_geometry():
    r = get_route("paper")
    s = r.scaled(0.2)
    assert s.speed() == pytest.approx(0.2)
    assert s.length() == pytest.approx(r.length())
    assert s.end_pose() == pytest.approx(r.end_pose())
    assert s.duration() == pytest.approx(r.duration() * V_TRAIN / 0.2)


@pytest.mark.parametrize("kwargs, match", [
    ({"start": (0, 0), "commands": [(0.1, 0, 1)]}, "start"),
    ({"start": (0, 0, 0), "commands": []}, "commands"),
    ({"start": (0, 0, 0), "commands": [(0.1, 0, -1)]}, "command"),
])
def test_bad_routes(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Route("bad", **kwargs)
    with pytest.raises(ValueError, match="route"):
        get_route("nowhere")


def test_path_metrics_on_an_l_shaped_path():
    path = np.array([[0, 0], [2, 0], [2, 2]], float)  # length 4
    d, s = project(np.array([[1.0, 0.5], [3.0, 1.0], [2.0, 2.0]]), path)
    np.testing.assert_allclose(d, [0.5, 1.0, 0.0])
    np.testing.assert_allclose(s, [1.0, 3.0, 4.0])
    traj = np.array([[0, 0], [1, 0.2], [2.3, 1.0], [2.2, 1.9]], float)
    m = path_metrics(traj, path, (2, 2), success_radius=0.5)
    assert m["success"] and m["final_distance"] == pytest.approx(math.hypot(0.2, 0.1))
    assert m["max_deviation"] == pytest.approx(0.3)
    assert m["coverage"] == pytest.approx(3.9 / 4)  # last point projects to s = 2 + 1.9
    far = path_metrics(traj + 5, path, (2, 2), success_radius=0.5)
    assert not far["success"] and far["coverage"] == 0.0
