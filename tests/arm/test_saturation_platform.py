"""Joint-speed saturation keeps direction; the joint tracking lag is a pure function."""

from __future__ import annotations

import numpy as np
import pytest

from setbased.arm import UR5_JOINT_SPEED_LIMITS_RPS, saturate_joint_speed
from setbased.errors import InvalidParameterError
from setbased.platforms.arm import JointTrackingParams, track_joints
from setbased.scenarios import load_scenario
from setbased.sim.arm import simulate


def test_saturation_scales_whole_vector() -> None:
    q_dot = np.array([6.0, -1.0, 0.5, 0.0, 0.0, 3.0])
    out = saturate_joint_speed(q_dot, UR5_JOINT_SPEED_LIMITS_RPS)
    assert out.scale == pytest.approx(np.pi / 6.0)
    assert np.max(np.abs(out.q_dot)) == pytest.approx(np.pi)
    np.testing.assert_allclose(out.q_dot / np.linalg.norm(out.q_dot), q_dot / np.linalg.norm(q_dot))
    small = saturate_joint_speed(q_dot * 0.1, UR5_JOINT_SPEED_LIMITS_RPS)
    assert small.scale == 1.0
    np.testing.assert_array_equal(small.q_dot, q_dot * 0.1)


def test_saturation_bad_input() -> None:
    with pytest.raises(InvalidParameterError, match="limits_rps"):
        saturate_joint_speed([1.0, 2.0], [1.0, 0.0])
    with pytest.raises(InvalidParameterError, match="q_dot"):
        saturate_joint_speed([1.0, float("nan")], [1.0, 1.0])


def test_tracking_lag_is_pure_and_converges() -> None:
    q = np.zeros(6)
    q_des = np.ones(6)
    same = track_joints(q, q_des, dt_s=0.008, params=JointTrackingParams())
    np.testing.assert_array_equal(same, q_des)
    assert same is not q_des
    lag = JointTrackingParams(time_constant_s=0.05)
    nxt = track_joints(q, q_des, dt_s=0.008, params=lag)
    assert np.all((nxt > 0) & (nxt < 1))
    np.testing.assert_array_equal(q, np.zeros(6))
    with pytest.raises(InvalidParameterError):
        JointTrackingParams(time_constant_s=-1.0)


def test_long_lag_needs_a_larger_mode_change_band() -> None:
    """The kinematic loop runs on q_des, so q_des keeps the band whatever the lag; the real
    arm q lags behind. With tau = 0.5 s it cuts into R_s by about 6 mm; a 15 mm band (the
    paper's "mode change limit", Section 2) keeps q out of the safe set."""
    scenario = load_scenario("ur5-column")
    robot = scenario.robot.model_copy(update={"tracking_time_constant_s": 0.5})
    lagged = scenario.model_copy(update={"robot": robot, "duration_s": 8.0})
    tight = simulate(lagged, backend="auto")
    assert np.max(np.abs(tight.q - tight.q_des)) > 1e-3
    assert np.min(tight.reference_clearance_m) > 0.0
    assert np.min(tight.clearance_m) < 0.0
    wide = lagged.controller.model_copy(update={"band_m": 0.015})
    safe = simulate(lagged.model_copy(update={"controller": wide}), backend="auto")
    assert np.min(safe.clearance_m) > 0.0
