"""The avoidance law in the kinematic vessel: R_s is held around stationary and moving obstacles.

Tolerance: with a 1 s heading time constant, 20 deg/s rate limit and dt = 0.1 s the vessel
stays within 1 m inside R_s and, once converged, within 3 m of it while avoiding.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.scenarios import parse_scenario
from setbased.sim.vessel import compute_metrics, simulate

from .helpers import scenario


def _tracking_band(result):
    d = result.distance_m[:, 0]
    oa = np.flatnonzero(result.mode == 1)
    rs = result.safe_radius_m[0]
    near = oa[d[oa] < rs + 3.0]  # converged part of the avoidance
    return d, oa, near, rs


def test_stationary_obstacle_safe_radius_held():
    data = scenario(
        islands=[{"center_m": [20.0, 1200.0], "safe_radius_m": 300.0, "mode_radius_m": 500.0}]
    )
    res = simulate(parse_scenario(data))
    d, oa, near, rs = _tracking_band(res)
    assert d.min() >= rs - 1.0
    assert len(near) > 0.5 * len(oa)  # most of the avoidance is spent on the circle
    assert np.all(np.abs(d[near] - rs) < 3.0)
    assert compute_metrics(res)["rejoined_path"]


@pytest.mark.parametrize(
    ("pos", "course", "speed"),
    [
        ([0.0, 1600.0], 270.0, 1.0),  # head-on
        ([-700.0, 1200.0], 0.0, 1.2),  # crossing from right
        ([0.0, 700.0], 90.0, 1.0),  # overtaking
    ],
)
def test_moving_obstacle_k_term_keeps_relative_distance_at_rs(pos, course, speed):
    data = scenario(
        targets=[
            {
                "position_m": pos,
                "course_deg": course,
                "speed_mps": speed,
                "safe_radius_m": 250.0,
                "mode_radius_m": 450.0,
            }
        ],
        duration_s=1200.0,
        path={"kind": "straight", "start_m": [0.0, 0.0], "end_m": [0.0, 4000.0]},
    )
    res = simulate(parse_scenario(data))
    d, oa, near, rs = _tracking_band(res)
    assert len(oa) > 100
    assert d.min() >= rs - 1.0
    assert len(near) > 0.4 * len(oa)
    assert np.all(np.abs(d[near] - rs) < 3.0)


def test_without_k_a_moving_obstacle_pushes_the_vessel_inside(monkeypatch):
    # the k term matters: with k forced to 0 the head-on target closes in below R_s
    import setbased.mobile.records as alg
    from setbased.mobile.avoidance import KTerm

    monkeypatch.setattr(alg, "k_term_saturated", lambda **_: KTerm(0.0, True))
    data = scenario(
        targets=[
            {
                "position_m": [0.0, 1600.0],
                "course_deg": 270.0,
                "speed_mps": 2.0,
                "safe_radius_m": 250.0,
                "mode_radius_m": 450.0,
            }
        ]
    )
    # the patch reaches the Python guidance only: the reference loop
    d = simulate(parse_scenario(data), backend="reference").distance_m[:, 0]
    assert d.min() < 250.0 - 5.0


@settings(max_examples=8, deadline=None, derandomize=True)
@given(
    offset=st.floats(-250.0, 250.0),
    radius=st.floats(150.0, 400.0),
    course=st.sampled_from([None, 0.0, 180.0, 270.0]),
)
def test_safe_set_stays_valid_property(offset, radius, course):
    """The set-based task that starts valid stays valid (within 1 m) and the path is rejoined."""
    if course is None:
        obstacles = {
            "islands": [
                {
                    "center_m": [offset, 1300.0],
                    "safe_radius_m": radius,
                    "mode_radius_m": radius + 200.0,
                }
            ]
        }
    else:
        obstacles = {
            "targets": [
                {
                    "position_m": [offset, 1500.0],
                    "course_deg": course,
                    "speed_mps": 0.8,
                    "safe_radius_m": radius,
                    "mode_radius_m": radius + 250.0,
                }
            ]
        }
    data = scenario(
        duration_s=1500.0,
        path={"kind": "straight", "start_m": [0.0, 0.0], "end_m": [0.0, 3500.0]},
        **obstacles,
    )
    m = compute_metrics(simulate(parse_scenario(data)))
    assert m["safe_set_violations"] == 0
    assert m["rejoined_path"]
