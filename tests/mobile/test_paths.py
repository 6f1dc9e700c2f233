import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from setbased.errors import InvalidParameterError
from setbased.mobile import PolylinePath, SinePath, StraightPath


def test_straight_path_frame_and_errors():
    path = StraightPath([0.0, 0.0], [0.0, 1000.0])  # NED: due east, alpha = pi/2
    assert path.gamma_p(10.0) == pytest.approx(math.pi / 2)
    err = path.errors(100.0, 30.0, 120.0)  # 30 m north of the path, 20 m ahead of theta
    assert err.along_track_m == pytest.approx(20.0)
    # y_e = -sin(gamma) dx + cos(gamma) dy = -30: north of an eastbound path is y_e < 0
    assert err.cross_track_m == pytest.approx(-30.0)
    assert path.update_theta(0.0, 30.0, 120.0) == pytest.approx(120.0)
    np.testing.assert_allclose(path.end_xy, (0.0, 1000.0), atol=1e-12)


def test_sine_from_heading_is_eq_45_46():
    alpha, amp, omega = 1.57, 50.0, 0.005
    path = SinePath.from_heading(
        alpha_rad=alpha, amplitude_m=amp, omega=omega, x0_m=3.0, y0_m=-2.0, length_m=4000.0
    )
    for theta in (0.0, 123.0, 2500.0):
        x = math.cos(alpha) * theta - amp * math.sin(alpha) * math.sin(omega * theta) + 3.0
        y = math.sin(alpha) * theta + amp * math.cos(alpha) * math.sin(omega * theta) - 2.0
        np.testing.assert_allclose(path.point(theta), (x, y), atol=1e-9)


@given(st.floats(0.0, 3000.0))
def test_sine_derivative_matches_finite_difference(theta):
    path = SinePath(
        amplitude_x_m=20.0,
        amplitude_y_m=-40.0,
        omega_x=0.01,
        omega_y=0.004,
        a=0.6,
        b=0.8,
        theta_end=3000.0,
    )
    h = 1e-4
    fd = (path.point(theta + h) - path.point(theta - h)) / (2 * h)
    np.testing.assert_allclose(path.derivative(theta), fd, atol=1e-6)


def test_projection_follows_curved_path():
    path = SinePath.from_heading(alpha_rad=0.3, amplitude_m=50.0, omega=0.005, length_m=3000.0)
    theta = 0.0
    for s in np.linspace(0.0, 2000.0, 200):
        px, py = path.point_xy(float(s))
        theta = path.update_theta(theta, px, py)
        assert abs(path.errors(theta, px, py).cross_track_m) < 1e-6
    assert theta == pytest.approx(2000.0, abs=1e-6)


def test_polyline_arc_length_and_corner():
    path = PolylinePath([[0, 0], [0, 0], [100, 0], [100, 50]])
    assert path.theta_end == pytest.approx(150.0)
    np.testing.assert_allclose(path.point(120.0), (100.0, 20.0))
    assert path.gamma_p(120.0) == pytest.approx(math.pi / 2)
    assert path.project(100.0, 30.0) == pytest.approx(130.0, abs=1e-6)


@pytest.mark.parametrize("wps", [[[1.0, 2.0]], [[1.0, 2.0], [1.0, 2.0]], []])
def test_polyline_needs_two_distinct_waypoints(wps):
    with pytest.raises(InvalidParameterError, match=r"path\.waypoints"):
        PolylinePath(np.array(wps, dtype=float).reshape(-1, 2))


def test_bad_paths_rejected():
    with pytest.raises(InvalidParameterError, match=r"path\.end"):
        StraightPath([0, 0], [0, 0])
    with pytest.raises(InvalidParameterError, match="finite"):
        StraightPath([0, math.nan], [0, 1])
    with pytest.raises(InvalidParameterError, match="reverse"):
        SinePath(amplitude_y_m=500.0, omega_y=0.01, a=1.0, b=0.0)
