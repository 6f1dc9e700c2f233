import math

import pytest

from setbased.errors import InvalidParameterError
from setbased.mobile import SinePath, StraightPath, los_guidance, los_heading, side_slip

from .kin import step


def test_los_heading_points_back_to_the_path():
    # on the left (y_e > 0) of an x-bound path: steer towards negative angle
    assert los_heading(0.0, 10.0, lookahead_m=10.0) == pytest.approx(-math.pi / 4)
    assert los_heading(0.0, 0.0, lookahead_m=10.0) == 0.0
    # side-slip term: sway to port (v > 0) is compensated by turning the other way
    psi = los_heading(0.0, 0.0, lookahead_m=10.0, sway_mps=1.0, surge_des_mps=1.0)
    assert psi == pytest.approx(-math.pi / 4)
    assert side_slip(0.0, 3.0) == 0.0
    with pytest.raises(InvalidParameterError, match="lookahead_m"):
        los_heading(0.0, 1.0, lookahead_m=0.0)


def _follow(path, x, y, psi, *, u, delta, dt, steps):
    theta = path.project(x, y)
    ys = []
    for _ in range(steps):
        out = los_guidance(path, theta, x, y, lookahead_m=delta, surge_des_mps=u)
        theta = out.theta
        ys.append(out.cross_track_m)
        x, y, psi = step(x, y, psi, out.psi_pf_rad, u=u, dt=dt, t_psi=0.5)
    return ys


def test_los_converges_to_straight_path():
    path = StraightPath([0.0, 0.0], [0.0, 5000.0])
    ys = _follow(path, 200.0, 0.0, 0.0, u=4.0, delta=150.0, dt=0.1, steps=6000)
    assert abs(ys[0]) == pytest.approx(200.0)
    assert max(abs(v) for v in ys[-1000:]) < 0.5


def test_los_converges_to_sine_path():
    path = SinePath.from_heading(alpha_rad=1.57, amplitude_m=50.0, omega=0.005, length_m=8000.0)
    ys = _follow(path, -150.0, 0.0, 1.57, u=4.0, delta=150.0, dt=0.1, steps=12000)
    assert max(abs(v) for v in ys[-3000:]) < 3.0
