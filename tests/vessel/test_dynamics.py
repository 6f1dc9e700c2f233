import math

import pytest

from setbased.errors import InvalidParameterError
from setbased.platforms.vessel import (
    AutopilotGains,
    GunnerusParams,
    KinematicVesselParams,
    gunnerus_control,
    gunnerus_rhs,
    gunnerus_step,
    kinematic_step,
)

P, G = GunnerusParams(), AutopilotGains()


def _run(state, u_des, psi_des, steps, current=(0.0, 0.0)):
    for _ in range(steps):
        state = gunnerus_step(state, gunnerus_control(state, u_des, psi_des, P, G), 0.1, P, current)
    return state


def test_reference_figures_of_marine_md():
    # steady 5 m/s needs about 47 kN of surge force
    d = gunnerus_rhs((0.0, 0.0, 0.0, 5.0, 0.0, 0.0), (47378.0, 0.0, 0.0), P)
    assert d[3] == pytest.approx(0.0, abs=1e-4)
    # mass matrix inverse is consistent
    assert P.m_inv[0] == pytest.approx(1.0 / (574127.69 + 26599.25))


def test_speed_and_heading_are_tracked():
    s = _run((0.0, 0.0, 0.0, 2.0, 0.0, 0.0), 4.0, math.radians(90.0), 1500)
    assert s[3] == pytest.approx(4.0, abs=0.01)
    assert s[2] == pytest.approx(math.radians(90.0), abs=math.radians(0.5))
    assert abs(s[5]) < 1e-3


def test_thrust_limits_and_yaw_rate_limit():
    s = (0.0, 0.0, 0.0, 4.0, 0.0, 0.0)
    tau = gunnerus_control(s, 10.0, math.pi / 2, P, G)
    assert tau[0] == pytest.approx(P.max_surge_force_n)
    assert abs(tau[1]) <= P.max_sway_force_n + 1e-9
    assert tau[2] == pytest.approx(P.thruster_x_m * tau[1])
    peak = 0.0
    for _ in range(600):
        s = gunnerus_step(s, gunnerus_control(s, 4.0, s[2] + 1.5, P, G), 0.1, P)
        peak = max(peak, abs(s[5]))
    assert peak < G.max_yaw_rate_radps  # the hull cannot turn faster than the reference limit
    assert peak > math.radians(2.0)


def test_current_drifts_a_ship_without_thrust():
    s = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for _ in range(100):
        s = gunnerus_step(s, (0.0, 0.0, 0.0), 0.1, P, (0.0, -0.5))
    assert s[1] == pytest.approx(-5.0, abs=1e-9)  # 10 s at 0.5 m/s towards the west
    assert s[0] == pytest.approx(0.0, abs=1e-12)


def test_kinematic_vessel_rate_limits():
    p = KinematicVesselParams(heading_time_constant_s=1.0, max_yaw_rate_radps=math.radians(3))
    s = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    s = kinematic_step(s, 4.0, math.pi, 1.0, p)
    assert s[2] == pytest.approx(math.radians(3.0))
    assert s[3] == pytest.approx(p.max_accel_mps2)
    assert s[4] == 0.0
    with pytest.raises(InvalidParameterError, match="heading_time_constant_s"):
        KinematicVesselParams(heading_time_constant_s=0.0)
    with pytest.raises(InvalidParameterError, match="max_yaw_rate_radps"):
        AutopilotGains(max_yaw_rate_radps=-1.0)


def test_pure_and_deterministic():
    s0 = (1.0, 2.0, 0.3, 3.0, 0.1, 0.01)
    a = _run(s0, 4.0, 1.0, 200)
    b = _run(s0, 4.0, 1.0, 200)
    assert a == b
    assert s0 == (1.0, 2.0, 0.3, 3.0, 0.1, 0.01)
