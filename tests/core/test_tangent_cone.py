import math

import numpy as np
import pytest

from setbased.core import in_tangent_cone, in_tangent_cone_array, in_tangent_cone_band, near_bound

INF = math.inf


@pytest.mark.parametrize(
    ("sigma", "rate", "lo", "hi", "expected"),
    [
        # line 1: strictly inside -> True whatever the rate
        (0.5, -10.0, 0.0, 1.0, True),
        (0.5, 10.0, 0.0, 1.0, True),
        (5.0, -1.0, 1.0, INF, True),
        # line 3: on/below the lower bound
        (0.0, 0.0, 0.0, 1.0, True),
        (0.0, 1.0, 0.0, 1.0, True),
        (-0.1, 0.5, 0.0, 1.0, True),
        (0.0, -1e-9, 0.0, 1.0, False),
        (-0.1, -0.5, 0.0, 1.0, False),
        # line 3: on/above the upper bound
        (1.0, 0.0, 0.0, 1.0, True),
        (1.0, -1.0, 0.0, 1.0, True),
        (1.2, -0.1, 0.0, 1.0, True),
        (1.0, 1e-9, 0.0, 1.0, False),
        (1.2, 0.1, 0.0, 1.0, False),
        # infinite bounds
        (1.0, -1.0, 1.0, INF, False),
        (1.0, 1.0, 1.0, INF, True),
        (-1e9, -1.0, -INF, 0.0, True),
    ],
)
def test_algorithm_1_truth_table(sigma, rate, lo, hi, expected):
    assert in_tangent_cone(sigma, rate, lo, hi) is expected


def test_band_zero_is_algorithm_1():
    for sigma in (-1.0, 0.0, 0.3, 1.0, 2.0):
        for rate in (-1.0, 0.0, 1.0):
            assert in_tangent_cone_band(sigma, rate, 0.0, 1.0, 0.0) == in_tangent_cone(
                sigma, rate, 0.0, 1.0
            )


def test_band_freezes_before_the_bound():
    # A hair inside the lower bound with an outward rate: Algorithm 1 says free (line 1), the
    # band variant says it must be frozen.
    assert in_tangent_cone(0.1005, -1.0, 0.1, INF)
    assert not in_tangent_cone_band(0.1005, -1.0, 0.1, INF, 0.001)
    assert in_tangent_cone_band(0.1005, 0.2, 0.1, INF, 0.001)
    # infinite bound stays infinite
    assert in_tangent_cone_band(1e12, 5.0, 0.1, INF, 0.001)


def test_near_bound():
    assert near_bound(0.1005, 0.1, INF, 0.001)
    assert not near_bound(0.2, 0.1, INF, 0.001)
    assert near_bound(-1.0, 0.1, INF, 0.001)
    assert near_bound(0.9995, 0.0, 1.0, 0.001)


def test_array_version_matches_the_scalar_truth_table():
    rng = np.random.default_rng(7)
    sigma = rng.choice([-1.0, 0.0, 0.5, 1.0, 2.0], size=400)
    rate = rng.choice([-1.0, 0.0, 1.0], size=400)
    lo = rng.choice([0.0, -INF], size=400)
    hi = rng.choice([1.0, INF], size=400)
    got = in_tangent_cone_array(sigma, rate, lo, hi)
    want = [in_tangent_cone(*args) for args in zip(sigma, rate, lo, hi)]
    assert got.tolist() == want


def test_discrete_prediction():
    from setbased.core import in_tangent_cone_discrete

    # dt = 0: the band test
    assert in_tangent_cone_discrete(0.2, -1.0, 0.1, INF, 0.001, 0.0)
    # fast enough to enter the band within one step: refused now, one step early
    assert not in_tangent_cone_discrete(0.2, -20.0, 0.1, INF, 0.001, 0.008)
    # the same speed moving away is fine
    assert in_tangent_cone_discrete(0.2, 20.0, 0.1, INF, 0.001, 0.008)
    # slow: the prediction stays outside the band
    assert in_tangent_cone_discrete(0.2, -1.0, 0.1, INF, 0.001, 0.008)
    # upper bounds too
    assert not in_tangent_cone_discrete(0.9, 20.0, -INF, 1.0, 0.001, 0.008)
