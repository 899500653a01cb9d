"""Routes (geometry, scaling, validation) and trajectory metrics."""

import math

import numpy as np
import pytest

from mbnav.nav import ROUTES, V_TEST, V_TRAIN, Route, get_route, path_metrics
from mbnav.nav.geometry import project
from mbnav.nav.route import PAPER_ALPHA, PAPER_V_UNIT, PAPER_W_UNIT, from_actions


def test_paper_route_is_the_authors_driven_route():
    """The authors' Rs_int actions in SI units: start (-1.0, -0.2) heading east, 12.5 s at
    0.348 m/s, 25 views, ending at the paper's end (0.72, -3.07) heading south."""
    r = get_route("paper")
    assert r.start == (-1.0, -0.2, 0.0)
    assert r.duration() == pytest.approx(12.5)
    assert r.speed() == pytest.approx(V_TRAIN) and V_TRAIN == pytest.approx(0.348)
    assert V_TEST == pytest.approx(0.4 * V_TRAIN) and V_TEST == pytest.approx(0.2 * PAPER_V_UNIT)
    assert r.last_view == pytest.approx(12.0)
    assert r.length() == pytest.approx(4.35)
    x, y, th = r.end_pose()
    assert math.hypot(x - 0.72, y + 3.07) < 0.01
    assert abs(math.degrees(th) + 90) < 2
    # the first command turns left (the authors' -0.05 is counter-clockwise), then right
    assert r.commands[0][1] == pytest.approx(0.05 * PAPER_W_UNIT)
    assert r.commands[1][1] == pytest.approx(-0.1 * PAPER_W_UNIT)
    assert PAPER_ALPHA == pytest.approx(3.97)
    assert set(ROUTES) >= {"paper", "kitchen_bedroom", "living", "dining_sofa"}


def test_kitchen_bedroom_keeps_the_earlier_stand_in_route():
    r = get_route("kitchen_bedroom")
    assert r.duration() == pytest.approx(12.0) and r.last_view is None
    assert r.end_pose()[:2] == pytest.approx((-2.85, -1.60), abs=1e-6)


def test_from_actions_converts_units():
    r = from_actions("a", (0, 0, 0), 0.5, [(0.1, 10)], v_unit=0.7, w_unit=4.0)
    assert r.commands == [(0.35, -0.4, 1.0)]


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
    ({"start": (0, 0, 0), "commands": [(0.1, 0, 1)], "last_view": 2.0}, "last_view"),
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
