"""Unicycle dynamics and the si-to-uni mapping as the Robotarium defines them."""

from __future__ import annotations

import math

import numpy as np

from setbased.platforms.unicycle import GTERNAL, clip_wheels, integrate, si_to_uni, wheel_speeds
from setbased.unicycle.presets import PRESETS, angular_limit_for


def test_si_to_uni_matches_the_reference_formula():
    poses = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, math.pi / 2]])
    dxi = np.array([[0.1, 0.1], [0.0, 0.0]])
    cmd = si_to_uni(dxi, poses, angular_velocity_limit=math.pi / 2)
    np.testing.assert_allclose(cmd[:, 0], [0.1, 0.0], atol=1e-15)
    # heading north, desired east: error -90 deg, v = 0, omega = w * (-pi/2) / (pi/2)
    np.testing.assert_allclose(cmd[:, 1], [0.0, -math.pi / 2], atol=1e-15)
    behind = si_to_uni(np.array([[-0.1], [0.0]]), np.zeros((3, 1)))
    assert behind[0, 0] < 0.0  # v is negative beyond 90 deg


def test_each_wheel_is_clipped_on_its_own():
    cmd = np.array([[0.2], [2.0]])
    wheels = wheel_speeds(cmd, GTERNAL)
    assert wheels.right[0] > GTERNAL.max_wheel_speed_radps
    out = clip_wheels(cmd, GTERNAL)
    w = wheel_speeds(out, GTERNAL)
    assert math.isclose(w.right[0], GTERNAL.max_wheel_speed_radps)
    assert math.isclose(w.left[0], wheels.left[0])  # the legal wheel is untouched
    assert out[1, 0] < 2.0


def test_forward_euler_step_and_wrap():
    pose = np.array([[0.0], [0.0], [math.pi - 0.01]])
    new = integrate(pose, np.array([[0.1], [1.0]]), GTERNAL)
    assert new[0, 0] == 0.1 * math.cos(math.pi - 0.01) * 0.033
    assert -math.pi < new[2, 0] < 0.0  # wrapped


def test_derived_angular_limit_keeps_wheels_legal():
    p = PRESETS["gternal"]
    worst = np.array([[p.params.speed_mps], [2.0 * p.angular_velocity_limit]])
    w = wheel_speeds(worst, GTERNAL)
    assert max(abs(w.left[0]), abs(w.right[0])) <= GTERNAL.max_wheel_speed_radps
    assert p.params.safe_radius_m > GTERNAL.collision_distance_max_m == 0.185
    assert angular_limit_for(GTERNAL, 0.08) > p.angular_velocity_limit - 1e-3


def test_integration_turns_with_the_clipped_omega():
    # v = 0.2, omega = 2: wheels (0.2 -+ 0.11) / 0.016 = 5.625 and 19.375 -> 12.5 rad/s, so the
    # robot realises v = 0.008 (5.625 + 12.5) = 0.145 m/s and omega = 0.016 * 6.875 / 0.11 = 1
    pose = np.zeros((3, 1))
    new = integrate(pose, np.array([[0.2], [2.0]]), GTERNAL)
    assert math.isclose(new[2, 0], 1.0 * 0.033, rel_tol=1e-12)
    assert math.isclose(new[0, 0], 0.145 * 0.033, rel_tol=1e-12)
    legal = integrate(pose, np.array([[0.05], [1.0]]), GTERNAL)  # no clipping needed
    assert math.isclose(legal[2, 0], 1.0 * 0.033, rel_tol=1e-12)
