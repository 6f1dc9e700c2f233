"""Arm tasks: finite-difference checks of every Jacobian, paper formulas, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from setbased.arm import (
    ArmState,
    CapsuleTask,
    ColumnTask,
    DHChain,
    FovAxisTask,
    FovTask,
    JointLimitTask,
    LinkPoint,
    PositionFovTask,
    PositionTask,
    SphereTask,
    StackedTask,
)
from setbased.errors import InvalidParameterError
from tests.arm.conftest import Q0, numeric_jacobian

TASKS = [
    PositionTask([0.5, 0.1, 0.3], gain=1.0),
    PositionTask([0.5, 0.1, 0.3], gain=1.0, point=LinkPoint(3, (0.0, 0.0, 0.05))),
    FovTask([1, 0, 0], gain=1.0),
    FovAxisTask([0, 1, 0], gain=1.0),
    PositionFovTask([0.55, 0.4, 0.3], [1, 0, 0], gain=0.4),
    StackedTask([PositionTask([0.5, 0.0, 0.3], gain=0.4), FovAxisTask([1, 0, 0], gain=0.4)]),
    SphereTask([0.3, 0.2, 0.1], radius_m=0.1),
    SphereTask([0.3, 0.2, 0.1], radius_m=0.1, point=LinkPoint(2)),
    ColumnTask([0.52, 0.0, 0.15], [0, 0, -1], radius_m=0.1),
    ColumnTask([0.1, 0.2, 0.0], [1, 2, 3], radius_m=0.1, point=LinkPoint(4, (0, 0.02, 0))),
    CapsuleTask([0.3, -0.2, 0.0], [0, 0, 1], length_m=0.2, radius_m=0.05),
    CapsuleTask([0.3, -0.2, 0.0], [1, 1, 0], length_m=0.1, radius_m=0.05, point=LinkPoint(3)),
    JointLimitTask(2, lower_rad=-1.0, upper_rad=1.0),
]


@pytest.mark.parametrize("task", TASKS, ids=lambda t: type(t).__name__)
def test_task_jacobian_finite_difference(
    task: object, robot: DHChain, rng: np.random.Generator
) -> None:
    assert hasattr(task, "value")
    assert hasattr(task, "jacobian")
    for _ in range(4):
        q = rng.uniform(-math.pi, math.pi, 6)
        jac = np.atleast_2d(task.jacobian(ArmState.compute(robot, q)))  # type: ignore[attr-defined]
        num = numeric_jacobian(
            lambda x: np.atleast_1d(task.value(ArmState.compute(robot, x))),  # type: ignore[attr-defined]
            q,
        )
        np.testing.assert_allclose(jac, np.atleast_2d(num), atol=2e-6)


def test_column_eq11_is_perpendicular_distance(robot: DHChain, rng: np.random.Generator) -> None:
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    col = ColumnTask([0.1, 0.2, 0.3], axis, radius_m=0.1)
    for _ in range(5):
        state = ArmState.compute(robot, rng.uniform(-3, 3, 6))
        d = state.ee_position - col.point_m
        expected = np.linalg.norm(d - axis * (d @ axis))
        assert col.value(state) == pytest.approx(expected, abs=1e-12)


def test_column_is_infinite_capsule_is_capped(robot: DHChain) -> None:
    state = ArmState.compute(robot, Q0)  # end effector at z = 0.30 m
    p = state.ee_position
    below = [p[0] + 0.2, p[1], 0.0]
    col = ColumnTask(below, [0, 0, -1], radius_m=0.05)
    cap = CapsuleTask(below, [0, 0, -1], length_m=0.1, radius_m=0.05)
    assert col.value(state) == pytest.approx(0.2, abs=1e-9)
    assert cap.value(state) == pytest.approx(math.hypot(0.2, p[2]), abs=1e-9)


def test_fov_value_and_epsilon(robot: DHChain) -> None:
    state = ArmState.compute(robot, Q0)
    fov = FovTask([1, 0, 0], gain=0.4)
    assert fov.value(state)[0] < 2e-3
    # At sigma_FOV = 0 the epsilon keeps eq. (20) finite.
    aligned = FovTask(state.ee_axis, gain=0.4)
    assert np.all(np.isfinite(aligned.jacobian(state)))


def test_stacked_task_is_position_over_fov(robot: DHChain) -> None:
    state = ArmState.compute(robot, Q0)
    task = PositionFovTask([0.55, 0.4, 0.3], [1, 0, 0], gain=0.4)
    assert task.dim == 4
    np.testing.assert_allclose(task.gain, 0.4 * np.eye(4))
    np.testing.assert_allclose(task.value(state)[:3], state.ee_position)
    np.testing.assert_allclose(task.jacobian(state)[:3], state.ee_jacobian[:3])


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: ColumnTask([0, 0, 0], [0, 0, 0], radius_m=0.1), "axis"),
        (lambda: SphereTask([0, 0, 0], radius_m=0.0), "radius_m"),
        (lambda: SphereTask([0, 0, 0], radius_m=-1.0), "radius_m"),
        (lambda: SphereTask([0, float("nan"), 0], radius_m=0.1), "center_m"),
        (lambda: CapsuleTask([0, 0, 0], [1, 0, 0], length_m=0.0, radius_m=0.1), "length_m"),
        (lambda: PositionTask([0, 0], gain=1.0), "goal_m"),
        (lambda: FovTask([0, 0, 0], gain=1.0), "view_direction"),
        (lambda: JointLimitTask(0, lower_rad=1.0, upper_rad=0.0), "upper"),
    ],
)
def test_bad_task_parameters_raise(make: object, field: str) -> None:
    with pytest.raises(InvalidParameterError, match=field):
        make()  # type: ignore[operator]
