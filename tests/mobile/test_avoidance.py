import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from setbased.errors import InfeasibleError, InvalidParameterError
from setbased.mobile import (
    ObstacleState,
    avoidance_heading,
    distance_rate,
    k_term,
    k_term_saturated,
    make_obstacle,
    obstacle_geometry,
)

from .kin import step


def test_geometry_eq_31_to_35():
    obs = ObstacleState(100.0, 0.0, -1.0, 0.0, 40.0, 80.0)  # moving towards -x
    g = obstacle_geometry(0.0, 0.0, obs)  # robot at the origin, obstacle closes in
    assert g.distance_m == pytest.approx(100.0)
    assert g.phi_rad == pytest.approx(math.pi)
    assert g.speed_mps == pytest.approx(1.0)
    assert g.course_rad == pytest.approx(math.pi)
    assert g.radial_speed_mps == pytest.approx(1.0)  # V_o > 0: closing
    assert g.e_m == pytest.approx(-60.0)
    # eq. (34) written with trig agrees with the projection
    assert g.radial_speed_mps == pytest.approx(g.speed_mps * math.cos(g.phi_rad - g.course_rad))


def test_k_is_zero_for_stationary_obstacle():
    assert k_term(speed_mps=3.0, radial_speed_mps=0.0, e_m=-50.0, lookahead_m=100.0) == 0.0


@given(
    u=st.floats(0.5, 10.0),
    ratio=st.floats(-0.95, 0.95),
    e=st.floats(-500.0, 500.0),
    delta=st.floats(1.0, 300.0),
)
def test_k_solves_its_defining_equation_with_sign_of_vo(u, ratio, e, delta):
    v_o = ratio * u
    k = k_term(speed_mps=u, radial_speed_mps=v_o, e_m=e, lookahead_m=delta)
    if k != 0.0:  # k underflows to 0 for |V_o| ~ 1e-250
        assert math.copysign(1.0, k) == math.copysign(1.0, v_o)
    lhs = u * k / math.hypot(delta, e + k)
    assert lhs == pytest.approx(v_o, rel=1e-7, abs=1e-9)


def test_k_precedence_bug_is_not_there():
    # (-b + sqrt(.))/2*a would be ((-b + sqrt(.)) / 2) * a: far off for a != 1
    u, v_o, e, delta = 5.0, 1.0, 0.0, 100.0
    a, b, c = u**2 - v_o**2, -2 * v_o**2 * e, -(v_o**2) * (delta**2 + e**2)
    right = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    wrong = (-b + math.sqrt(b * b - 4 * a * c)) / 2 * a
    k = k_term(speed_mps=u, radial_speed_mps=v_o, e_m=e, lookahead_m=delta)
    assert k == pytest.approx(right)
    assert k != pytest.approx(wrong)
    assert k == pytest.approx(delta / math.sqrt(24.0))  # U k / sqrt(D^2 + k^2) = V_o, e = 0


@pytest.mark.parametrize("v_o", [3.0, -3.0, 4.5])
def test_k_infeasible_is_reported_not_divided(v_o):
    with pytest.raises(InfeasibleError, match="V_o"):
        k_term(speed_mps=3.0, radial_speed_mps=v_o, e_m=0.0, lookahead_m=100.0)
    kt = k_term_saturated(speed_mps=3.0, radial_speed_mps=v_o, e_m=0.0, lookahead_m=100.0)
    assert not kt.feasible
    assert math.isfinite(kt.k_m)
    assert math.copysign(1.0, kt.k_m) == math.copysign(1.0, v_o)


def test_avoidance_heading_directions():
    # robot on the safe circle at phi = 0: lambda = +1 heads along +90 deg (increasing phi)
    assert avoidance_heading(0.0, 0.0, 0.0, 1, lookahead_m=50.0, beta_des_rad=0.0) == (
        pytest.approx(math.pi / 2)
    )
    assert avoidance_heading(0.0, 0.0, 0.0, -1, lookahead_m=50.0, beta_des_rad=0.0) == (
        pytest.approx(-math.pi / 2)
    )
    # far outside (e -> -inf): heads towards the obstacle; inside: away from it
    assert abs(avoidance_heading(0.0, -1e9, 0.0, 1, lookahead_m=50.0, beta_des_rad=0.0)) == (
        pytest.approx(math.pi, abs=1e-6)
    )
    assert avoidance_heading(0.0, 1e9, 0.0, 1, lookahead_m=50.0, beta_des_rad=0.0) == (
        pytest.approx(0.0, abs=1e-6)
    )
    assert distance_rate(2.0, 0.0, 0.0, 0.0, 0.5) == pytest.approx(1.5)  # eq. (42)


def test_make_obstacle_validates():
    with pytest.raises(InvalidParameterError, match="mode_radius_m"):
        make_obstacle(0.0, 0.0, safe_radius_m=10.0, mode_radius_m=10.0)
    with pytest.raises(InvalidParameterError, match="safe_radius_m"):
        make_obstacle(0.0, 0.0, safe_radius_m=-1.0, mode_radius_m=10.0)
    with pytest.raises(InvalidParameterError, match="x_m"):
        make_obstacle(math.inf, 0.0, safe_radius_m=1.0, mode_radius_m=10.0)


def _circle(obs_v, *, steps, u=2.0, rs=50.0, delta=20.0, dt=0.05):
    """Track the safe circle with (30) in a near-ideal kinematic model; returns distances."""
    ox, oy = 0.0, 0.0
    x, y, psi = -rs, 0.0, math.pi / 2
    dists = []
    for _ in range(steps):
        obs = ObstacleState(ox, oy, obs_v[0], obs_v[1], rs, 2 * rs)
        g = obstacle_geometry(x, y, obs)
        k = k_term(speed_mps=u, radial_speed_mps=g.radial_speed_mps, e_m=g.e_m, lookahead_m=delta)
        psi_des = avoidance_heading(g.phi_rad, g.e_m, k, -1, lookahead_m=delta, beta_des_rad=0.0)
        x, y, psi = step(x, y, psi, psi_des, u=u, dt=dt, t_psi=0.05, r_max=50.0)
        ox, oy = ox + obs_v[0] * dt, oy + obs_v[1] * dt
        dists.append(math.hypot(x - ox, y - oy))
    return dists


def test_stationary_obstacle_safe_radius_held():
    d = _circle((0.0, 0.0), steps=4000)
    assert min(d) > 50.0 - 0.5
    assert max(d[500:]) < 50.0 + 0.5


@pytest.mark.parametrize("v", [(0.8, 0.0), (0.0, -0.6), (0.5, 0.5)])
def test_k_term_keeps_relative_distance_at_rs_for_moving_obstacle(v):
    d = _circle(v, steps=4000)
    assert min(d[200:]) > 50.0 - 1.0
    assert max(d[200:]) < 50.0 + 1.0
