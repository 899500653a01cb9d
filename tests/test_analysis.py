"""Tests of mbnav.analysis: intervals against known values; plots against a real tiny run."""

from __future__ import annotations

import pytest

from mbnav.analysis import wilson_interval


@pytest.mark.parametrize(
    ("k", "n", "conf", "expected"),
    [
        # Wilson score interval, values from the closed form (e.g. Newcombe 1998, Table I).
        (8, 10, 0.95, (0.4902, 0.9433)),
        (0, 10, 0.95, (0.0, 0.2775)),
        (10, 10, 0.95, (0.7225, 1.0)),
        (50, 100, 0.95, (0.4038, 0.5962)),
        (15, 148, 0.95, (0.0624, 0.1605)),
        (1, 29, 0.95, (0.0061, 0.1718)),
        (0, 20, 0.95, (0.0, 0.1611)),
        (81, 263, 0.95, (0.2553, 0.3662)),
    ],
)
def test_wilson_interval_known_values(k, n, conf, expected):
    low, high = wilson_interval(k, n, conf)
    assert low == pytest.approx(expected[0], abs=1e-4)
    assert high == pytest.approx(expected[1], abs=1e-4)


def test_wilson_interval_contains_rate_and_narrows_with_n():
    lo1, hi1 = wilson_interval(5, 10)
    lo2, hi2 = wilson_interval(50, 100)
    assert lo1 < 0.5 < hi1 and lo2 < 0.5 < hi2
    assert hi2 - lo2 < hi1 - lo1


@pytest.mark.parametrize(
    ("k", "n", "conf", "param"),
    [(11, 10, 0.95, "successes"), (-1, 10, 0.95, "successes"), (0, 0, 0.95, "n"),
     (1, 2, 1.0, "confidence"), (1.5, 3, 0.95, "successes")],
)
def test_wilson_interval_rejects_bad_input(k, n, conf, param):
    with pytest.raises(ValueError, match=param):
        wilson_interval(k, n, conf)
