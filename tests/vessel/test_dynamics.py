import itertools
import math

import numpy as np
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


def _reference_matrices(p, nu):
    """M, C_RB(nu), C_A(nu), D(nu) written out from the NTNU COLAV simulator's model (x_g = 0)."""
    u, v, r = nu
    m = p.mass_kg
    ma = np.reshape(np.array(p.added_mass), (3, 3))
    mass = np.diag([m, m, p.inertia_kgm2]) + ma
    c_rb = np.array([[0.0, 0.0, -m * v], [0.0, 0.0, m * u], [m * v, -m * u, 0.0]])
    xu, yv, yr = -ma[0, 0], -ma[1, 1], -ma[1, 2]
    c_a = np.array(
        [
            [0.0, 0.0, yv * v + yr * r],
            [0.0, 0.0, -xu * u],
            [-(yv * v + yr * r), xu * u, 0.0],
        ]
    )
    dl, dq = np.array(p.linear_damping), np.array(p.quadratic_damping)
    damping = np.diag(dl + dq * np.abs(nu))
    return mass, c_rb, c_a, damping


def test_coriolis_does_no_work():
    # nu . (C_RB(nu) + C_A(nu)) nu == 0: without damping and thrust the force is workless
    free = GunnerusParams(linear_damping=(0.0, 0.0, 0.0), quadratic_damping=(0.0, 0.0, 0.0))
    rng = np.random.default_rng(3)
    mass = _reference_matrices(free, np.zeros(3))[0]
    for _ in range(50):
        nu = rng.normal(size=3) * (4.0, 1.5, 0.05)
        d = gunnerus_rhs((0.0, 0.0, 0.0, *nu), (0.0, 0.0, 0.0), free)
        force = mass @ np.array(d[3:])  # = -C_RB nu - C_A nu
        assert float(nu @ force) == pytest.approx(0.0, abs=1e-6 * float(np.abs(force).sum()))


def test_turning_manoeuvre_matches_the_reference_matrices():
    """A starboard turn under the autopilot (sway builds up): rhs equals the matrix form."""
    s = (0.0, 0.0, 0.0, 4.0, 0.0, 0.0)
    peak_sway = 0.0
    for k in range(900):
        tau = gunnerus_control(s, 4.0, s[2] + 1.0, P, G)  # keep turning to starboard
        nu = np.array(s[3:])
        mass, c_rb, c_a, damping = _reference_matrices(P, nu)
        want = np.linalg.solve(mass, -(c_rb + c_a + damping) @ nu + np.array(tau))
        got = np.array(gunnerus_rhs(s, tau, P)[3:])
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), k
        c, sn = math.cos(s[2]), math.sin(s[2])
        assert gunnerus_rhs(s, tau, P)[:3] == pytest.approx(
            (c * s[3] - sn * s[4], sn * s[3] + c * s[4], s[5])
        )
        s = gunnerus_step(s, tau, 0.1, P)
        peak_sway = max(peak_sway, abs(s[4]))
    assert s[5] > math.radians(1.0)  # turning to starboard (r > 0) ...
    assert s[4] < -0.1  # ... with the hull slipping to port, outwards
    assert peak_sway > 0.5


def test_rk4_is_fourth_order():
    tau = (50e3, -20e3, -311e3)
    s0 = (0.0, 0.0, 0.3, 4.0, -0.5, 0.02)  # |v| and r stay away from 0 (no |.| kinks)

    def final(dt):
        s = s0
        for _ in range(round(40.0 / dt)):
            s = gunnerus_step(s, tau, dt, P)
        return np.array(s)

    ref = final(0.01)
    errs = [float(np.max(np.abs(final(dt) - ref))) for dt in (0.8, 0.4, 0.2)]
    orders = [math.log2(a / b) for a, b in itertools.pairwise(errs)]
    assert all(3.8 < q < 4.4 for q in orders), orders


def test_plant_fast_path_is_bit_identical_to_the_reference_over_whole_runs():
    """VesselPlant's unpacked kernel = gunnerus_control + gunnerus_step, bit for bit."""
    from setbased.contract import VesselCommand
    from setbased.platforms.vessel import VesselPlant, VesselState

    rng = np.random.default_rng(7)
    saturated = 0
    for trial in range(12):
        current = (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))) if trial % 2 else (0, 0)
        plant = VesselPlant(model="gunnerus", current_ne_mps=current)
        own = tuple(float(v) for v in rng.normal(size=6) * (50, 50, 3, 3, 0.5, 0.05))
        state, ref = VesselState(0.0, own), own
        dt = float(rng.uniform(0.05, 0.5))
        for k in range(300):
            if k % 50 == 0:
                cmd = VesselCommand(float(rng.uniform(0, 9)), float(rng.uniform(-7, 7)))
            tau = gunnerus_control(ref, cmd.surge_mps, cmd.heading_rad, P, G)
            saturated += abs(tau[0]) == P.max_surge_force_n or abs(tau[1]) == P.max_sway_force_n
            assert plant.forces(state, cmd) == tau
            ref = gunnerus_step(ref, tau, dt, P, plant.current_ne_mps)
            state = plant.step(state, cmd, dt)
            assert state.own == ref
    assert saturated > 100  # the clipped branches were exercised too
