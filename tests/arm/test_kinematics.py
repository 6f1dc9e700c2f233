"""DH chains and the UR5: forward kinematics, geometric Jacobians (finite differences)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from setbased.arm import ArmState, DHChain, LinkPoint, ur5
from setbased.errors import InvalidParameterError
from tests.arm.conftest import Q0, numeric_jacobian


def test_start_pose_matches_issue(robot: DHChain) -> None:
    pose = robot.forward_kinematics(Q0)
    np.testing.assert_allclose(pose[:3, 3], [0.50, -0.40, 0.30], atol=2e-3)
    np.testing.assert_allclose(pose[:3, 2], [1.0, 0.0, 0.0], atol=1e-3)


def test_presets_differ_and_are_six_dof() -> None:
    paper, nominal = ur5("paper"), ur5("nominal")
    assert paper.n == nominal.n == 6
    np.testing.assert_allclose(paper.d_m, [0.089, 0, 0, 0.109, 0.095, 0.082])
    np.testing.assert_allclose(nominal.a_m[2], -0.39225)
    np.testing.assert_allclose(paper.alpha_rad, [math.pi / 2, 0, 0, math.pi / 2, -math.pi / 2, 0])
    assert not np.allclose(paper.forward_kinematics(Q0), nominal.forward_kinematics(Q0))


def test_unknown_preset_raises() -> None:
    with pytest.raises(InvalidParameterError, match="preset"):
        ur5("ur10")


def test_dh_length_mismatch_and_nan_raise() -> None:
    with pytest.raises(InvalidParameterError, match=r"dh\.d_m"):
        DHChain.from_table(a_m=[0, 1], alpha_rad=[0, 0], d_m=[0])
    with pytest.raises(InvalidParameterError, match="finite"):
        DHChain.from_table(a_m=[0, float("nan")], alpha_rad=[0, 0], d_m=[0, 0])
    with pytest.raises(InvalidParameterError, match="shape"):
        ur5().forward_kinematics([0.0] * 5)


def test_ee_jacobian_finite_difference(robot: DHChain, rng: np.random.Generator) -> None:
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, 6)
        jac = robot.jacobian(q)
        assert jac.shape == (6, 6)
        num = numeric_jacobian(lambda x: robot.forward_kinematics(x)[:3, 3], q)
        np.testing.assert_allclose(jac[:3], num, atol=1e-7)
        # Angular rows: R_dot R^T = skew(omega) for each joint direction.
        rot = robot.forward_kinematics(q)[:3, :3]
        drot = numeric_jacobian(lambda x: robot.forward_kinematics(x)[:3, :3].ravel(), q)
        for i in range(6):
            w = drot[:, i].reshape(3, 3) @ rot.T
            np.testing.assert_allclose([w[2, 1], w[0, 2], w[1, 0]], jac[3:, i], atol=1e-7)


@pytest.mark.parametrize(
    "point",
    [LinkPoint(0), LinkPoint(2), LinkPoint(3, (0.05, -0.02, 0.1)), LinkPoint(6, (0, 0, 0.1))],
)
def test_link_point_jacobian_finite_difference(
    robot: DHChain, rng: np.random.Generator, point: LinkPoint
) -> None:
    q = rng.uniform(-math.pi, math.pi, 6)
    jac = ArmState.compute(robot, q).point_jacobian(point)
    num = numeric_jacobian(lambda x: ArmState.compute(robot, x).point_position(point), q)
    np.testing.assert_allclose(jac, num, atol=1e-7)


def test_axis_jacobian_finite_difference(robot: DHChain, rng: np.random.Generator) -> None:
    q = rng.uniform(-math.pi, math.pi, 6)
    jac = ArmState.compute(robot, q).axis_jacobian()
    num = numeric_jacobian(lambda x: ArmState.compute(robot, x).ee_axis, q)
    np.testing.assert_allclose(jac, num, atol=1e-7)


def test_bad_link_index_raises(robot: DHChain) -> None:
    with pytest.raises(InvalidParameterError, match="link"):
        ArmState.compute(robot, Q0).point_position(LinkPoint(7))
