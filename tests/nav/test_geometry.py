"""mbnav.nav.geometry: the one polyline length / projection and the exact unicycle step."""

from __future__ import annotations

import math

import numpy as np

from mbnav.nav import get_route
from mbnav.nav.geometry import Polyline, integrate, polyline_length, project


def test_polyline_length_projection_and_parametrisation_agree():
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [3.0, 4.0]])   # a zero-length last segment
    assert polyline_length(xy) == 7.0
    pl = Polyline(xy)
    assert pl.length == 7.0 and np.allclose(pl.point(5.0), [3.0, 2.0])
    d, s = project(np.array([[1.0, -0.5], [4.0, 2.0], [9.0, 9.0]]), xy)
    assert np.allclose(d, [0.5, 1.0, math.hypot(6, 5)]) and np.allclose(s, [1.0, 5.0, 7.0])
    assert pl.project(np.array([4.0, 2.0]), 0.0, 7.0) == 5.0
    assert pl.project(np.array([4.0, 2.0]), 0.0, 2.0) == 2.0          # the window bounds it


def test_integrate_is_exact_on_circles_and_lines():
    x, y, th = 0.0, 0.0, 0.0
    for _ in range(8):                                 # 8 arcs of π/4 at radius 2: a full circle
        x, y, th = integrate(x, y, th, 0.5, 0.25, math.pi)
    assert math.isclose(th, 2 * math.pi) and abs(x) < 1e-12 and abs(y) < 1e-12
    x, y, th = integrate(1.0, 2.0, math.pi / 2, 0.4, 0.0, 2.5)         # straight north, 1 m
    assert math.isclose(x, 1.0, abs_tol=1e-12) and y == 3.0 and th == math.pi / 2
    x, y, th = get_route("kitchen_bedroom").end_pose()  # the documented end of that route
    assert math.isclose(math.hypot(x - -2.85, y - -1.60), 0.0, abs_tol=0.02)
