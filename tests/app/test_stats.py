"""``wilson_interval`` and ``mcnemar_exact`` on scipy give the numbers of the closed forms they
replaced: the hand-written Wilson score interval and the exact binomial tail, kept here as the
reference implementations (the package's code before it moved to scipy), on a grid of counts."""

from __future__ import annotations

import math
from statistics import NormalDist

import pytest

from mbnav.analysis import mcnemar_exact, wilson_interval


def reference_wilson(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    p = successes / n
    z = NormalDist().inv_cdf(1.0 - (1.0 - confidence) / 2.0)
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def reference_mcnemar(only_a: int, only_b: int) -> float:
    n, k = only_a + only_b, min(only_a, only_b)
    if n == 0:
        return 1.0
    return min(1.0, 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n)


GRID_N = [1, 2, 3, 5, 10, 20, 25, 50, 99, 100, 250, 1000]


@pytest.mark.parametrize("confidence", [0.5, 0.9, 0.95, 0.99, 0.999])
def test_wilson_matches_the_closed_form_on_a_grid(confidence):
    for n in GRID_N:
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n} & set(range(n + 1))):
            got = wilson_interval(k, n, confidence)
            ref = reference_wilson(k, n, confidence)
            assert got == pytest.approx(ref, rel=1e-12, abs=1e-15), (k, n, confidence)
            assert 0.0 <= got[0] <= k / n <= got[1] <= 1.0


def test_wilson_known_values():
    # values of the closed form, printed before the change (15 significant digits)
    for (k, n), (low, high) in {(8, 10): (0.490162471536642, 0.943317848545625),
                                (0, 20): (0.0, 0.161125158052819),
                                (20, 20): (0.838874841947181, 1.0),
                                (97, 100): (0.915480635709472, 0.989745475975961),
                                (3, 7): (0.15821985525147, 0.749541635472343)}.items():
        assert wilson_interval(k, n) == pytest.approx((low, high), rel=1e-13, abs=1e-15)


def test_mcnemar_matches_the_binomial_tail_on_a_grid():
    for a in range(0, 41):
        for b in range(0, 41):
            assert mcnemar_exact(a, b) == pytest.approx(reference_mcnemar(a, b), rel=1e-12), (a, b)
    for a, b in [(0, 200), (60, 140), (100, 100), (3, 500)]:
        assert mcnemar_exact(a, b) == pytest.approx(reference_mcnemar(a, b), rel=1e-12, abs=1e-300)


def test_mcnemar_known_values():
    assert mcnemar_exact(0, 0) == 1.0 and mcnemar_exact(7, 7) == 1.0
    assert mcnemar_exact(0, 5) == pytest.approx(0.0625, rel=1e-14)
    assert mcnemar_exact(1, 9) == pytest.approx(0.021484375, rel=1e-14)       # 2·11/1024
    assert mcnemar_exact(6, 28) == pytest.approx(0.00019512558355927467, rel=1e-12)


@pytest.mark.parametrize("call, param", [((1, 0), "n="), ((3, 2), "successes="),
                                         ((1.5, 2), "successes="), ((1, 2, 1.0), "confidence=")])
def test_wilson_bad_input_names_the_parameter(call, param):
    with pytest.raises(ValueError, match=f"^{param}.* is invalid: must be"):
        wilson_interval(*call)


def test_mcnemar_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match=r"^only_b=-1 is invalid: must be an integer >= 0$"):
        mcnemar_exact(2, -1)
