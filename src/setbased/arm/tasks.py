"""Equality tasks of the arm: end-effector position, field of view, and both stacked.

All tasks read an :class:`~setbased.arm.kinematics.ArmState` (one forward kinematics per
step). Set-based tasks (obstacles, joint limits) live in :mod:`setbased.arm.obstacles`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array, positive_float, unit_vector
from setbased.arm.kinematics import ArmState, LinkPoint, end_effector
from setbased.core.tasks import EqualityTask
from setbased.errors import InvalidParameterError

__all__ = [
    "FovAxisTask",
    "FovTask",
    "PositionFovTask",
    "PositionTask",
    "StackedTask",
    "fov_value_jacobian",
]

#: Default offset added to the denominator of eq. (20) (the paper's small epsilon) [-].
FOV_DENOMINATOR_OFFSET = 1e-6


class PositionTask(EqualityTask[ArmState]):
    """Position of a point on the arm, sigma_pos = p (eq. (15)-(16)).

    Args:
        goal_m: Desired position [m], shape (3,).
        gain: Lambda [1/s] (scalar, (3,) or (3, 3)).
        point: Which point (default: the end-effector origin).
        name: Task label.
    """

    def __init__(
        self,
        goal_m: ArrayLike,
        *,
        gain: float | FloatArray,
        point: LinkPoint | None = None,
        name: str = "position",
    ) -> None:
        super().__init__(name, desired=finite_array(f"{name}.goal_m", goal_m, (3,)), gain=gain)
        self.point = end_effector() if point is None else point

    @property
    def goal_m(self) -> FloatArray:
        """The desired position [m], shape (3,) (a view of ``desired``)."""
        return self.desired

    def set_target(self, goal_m: ArrayLike) -> None:
        """Move the goal [m], shape (3,), at run time (as mink's ``set_target``)."""
        self.desired = finite_array(f"{self.name}.goal_m", goal_m, (3,))

    def value(self, state: ArmState) -> FloatArray:
        """p [m], shape (3,)."""
        return state.point_position(self.point)

    def jacobian(self, state: ArmState) -> FloatArray:
        """dp/dq, shape (3, n)."""
        return state.point_jacobian(self.point)


def fov_value_jacobian(
    state: ArmState, view_direction: FloatArray, denominator_offset: float
) -> tuple[float, FloatArray]:
    """sigma_FOV = |nu_des - nu| (eq. (19)) and its Jacobian (eq. (20)).

    J_FOV = -(nu_des - nu)^T J_FOV,3DOF / (sigma_FOV + offset): the paper adds a small
    epsilon (here ``denominator_offset``, not to be confused with a tangent-cone band) to the
    denominator because eq. (20) is undefined at sigma_FOV = 0.

    Returns:
        (sigma_FOV [-], J_FOV of shape (n,)).
    """
    diff = view_direction - state.ee_axis
    sigma = float(np.sqrt(diff @ diff))
    jac: FloatArray = -(diff @ state.axis_jacobian()) / (sigma + denominator_offset)
    return sigma, jac


class FovTask(EqualityTask[ArmState]):
    """Field of view as the norm of the axis error (eq. (17)-(20)), desired value 0.

    Args:
        view_direction: nu_des (normalised), shape (3,).
        gain: Lambda [1/s] (scalar).
        denominator_offset: Added to the denominator of eq. (20) (the paper's epsilon).
        name: Task label.
    """

    def __init__(
        self,
        view_direction: ArrayLike,
        *,
        gain: float | FloatArray,
        denominator_offset: float = FOV_DENOMINATOR_OFFSET,
        name: str = "fov",
    ) -> None:
        super().__init__(name, desired=np.zeros(1), gain=gain)
        self.view_direction = unit_vector(f"{name}.view_direction", view_direction)
        self.denominator_offset = positive_float(f"{name}.denominator_offset", denominator_offset)

    def value(self, state: ArmState) -> FloatArray:
        """sigma_FOV, shape (1,)."""
        sigma, _ = fov_value_jacobian(state, self.view_direction, self.denominator_offset)
        return np.array([sigma])

    def jacobian(self, state: ArmState) -> FloatArray:
        """J_FOV, shape (1, n)."""
        return fov_value_jacobian(state, self.view_direction, self.denominator_offset)[1][None, :]


class FovAxisTask(EqualityTask[ArmState]):
    """Singularity-free field of view: the axis itself, sigma = nu, desired nu_des (eq. (17)).

    Its Jacobian is d nu / d q (eq. (18)), defined everywhere, so no epsilon is needed. The
    task has three rows of rank two (rotation about nu does not move nu); the damped
    pseudo-inverse handles the rank deficit.

    Args:
        view_direction: nu_des (normalised), shape (3,).
        gain: Lambda [1/s].
        name: Task label.
    """

    def __init__(
        self, view_direction: ArrayLike, *, gain: float | FloatArray, name: str = "fov-axis"
    ) -> None:
        direction = unit_vector(f"{name}.view_direction", view_direction)
        super().__init__(name, desired=direction, gain=gain)
        self.view_direction = direction

    def value(self, state: ArmState) -> FloatArray:
        """nu, shape (3,)."""
        axis: FloatArray = state.ee_axis.copy()
        return axis

    def jacobian(self, state: ArmState) -> FloatArray:
        """d nu / d q, shape (3, n)."""
        return state.axis_jacobian()


class PositionFovTask(EqualityTask[ArmState]):
    """End-effector position and field of view stacked into one 4-row task (Section 4.2).

    sigma_1 = [p; sigma_FOV], sigma_1,des = [goal; 0] (eq. (21)), Jacobian [J_pos; J_FOV].

    Args:
        goal_m: Desired end-effector position [m], shape (3,).
        view_direction: nu_des, shape (3,) (eq. (22)).
        gain: Lambda_1 [1/s] (scalar, (4,) or (4, 4); eq. (23)).
        denominator_offset: Added to the denominator of eq. (20) (the paper's epsilon).
        name: Task label.
    """

    def __init__(
        self,
        goal_m: ArrayLike,
        view_direction: ArrayLike,
        *,
        gain: float | FloatArray,
        denominator_offset: float = FOV_DENOMINATOR_OFFSET,
        name: str = "position+fov",
    ) -> None:
        #: Every parameter the fast path reads at each step, packed (desired (4), desired
        #: rate (4), view direction (3), denominator offset, gain (4 x 4) row-major); the
        #: attributes below are views of it, so a setter is seen at the next step.
        self.live = np.zeros(28)
        goal = finite_array(f"{name}.goal_m", goal_m, (3,))
        super().__init__(name, desired=np.concatenate([goal, [0.0]]), gain=gain)
        self.view_direction = unit_vector(f"{name}.view_direction", view_direction)
        self.denominator_offset = positive_float(f"{name}.denominator_offset", denominator_offset)

    @property
    def desired(self) -> FloatArray:
        """sigma_des = [goal; 0], shape (4,) (a view of ``live``)."""
        return self.live[0:4]

    @desired.setter
    def desired(self, value: FloatArray) -> None:
        self.live[0:4] = np.asarray(value, dtype=np.float64).reshape(4)

    @property
    def desired_rate(self) -> FloatArray:
        """sigma_dot_des, shape (4,) (a view of ``live``)."""
        return self.live[4:8]

    @desired_rate.setter
    def desired_rate(self, value: FloatArray) -> None:
        self.live[4:8] = np.asarray(value, dtype=np.float64).reshape(4)

    @property
    def view_direction(self) -> FloatArray:
        """nu_des, shape (3,) (a view of ``live``)."""
        return self.live[8:11]

    @view_direction.setter
    def view_direction(self, value: FloatArray) -> None:
        self.live[8:11] = np.asarray(value, dtype=np.float64).reshape(3)

    @property
    def denominator_offset(self) -> float:
        """The epsilon of eq. (20)."""
        return float(self.live[11])

    @denominator_offset.setter
    def denominator_offset(self, value: float) -> None:
        self.live[11] = value

    @property
    def gain(self) -> FloatArray:
        """Lambda_1, shape (4, 4) (a view of ``live``)."""
        return self.live[12:28].reshape(4, 4)

    @gain.setter
    def gain(self, value: FloatArray) -> None:
        self.live[12:28] = np.asarray(value, dtype=np.float64).reshape(16)

    @property
    def goal_m(self) -> FloatArray:
        """The desired end-effector position [m], shape (3,) (a view of ``desired``)."""
        return self.desired[:3]

    def set_target(self, goal_m: ArrayLike) -> None:
        """Move the goal [m], shape (3,), at run time (as mink's ``set_target``); every
        backend reads it at the next step."""
        goal = finite_array(f"{self.name}.goal_m", goal_m, (3,))
        self.desired = np.concatenate([goal, [0.0]])

    def set_view_direction(self, view_direction: ArrayLike) -> None:
        """Change nu_des, shape (3,) (normalised here), at run time."""
        self.view_direction = unit_vector(f"{self.name}.view_direction", view_direction)

    def value(self, state: ArmState) -> FloatArray:
        """[p; sigma_FOV], shape (4,)."""
        sigma, _ = fov_value_jacobian(state, self.view_direction, self.denominator_offset)
        return np.concatenate([state.ee_position, [sigma]])

    def jacobian(self, state: ArmState) -> FloatArray:
        """[J_pos; J_FOV], shape (4, n)."""
        _, jac = fov_value_jacobian(state, self.view_direction, self.denominator_offset)
        return np.vstack([state.ee_jacobian[:3], jac[None, :]])


class StackedTask(EqualityTask[ArmState]):
    """Several equality tasks stacked into one priority level (as Section 4.2 stacks
    position and field of view): values and desired values concatenated, Jacobians stacked,
    gains block-diagonal.

    Args:
        tasks: The tasks to stack, in row order.
        name: Task label (default: the names joined by ``+``).
    """

    def __init__(self, tasks: list[EqualityTask[ArmState]], *, name: str | None = None) -> None:
        if not tasks:
            raise InvalidParameterError("tasks", tasks, "must hold at least one task")
        dims = [t.dim for t in tasks]
        gain = np.zeros((sum(dims), sum(dims)))
        start = 0
        for task, dim in zip(tasks, dims):
            gain[start : start + dim, start : start + dim] = task.gain
            start += dim
        label = name or "+".join(t.name for t in tasks)
        super().__init__(
            label,
            desired=np.concatenate([t.desired for t in tasks]),
            gain=gain,
            desired_rate=np.concatenate([t.desired_rate for t in tasks]),
        )
        self.tasks = tuple(tasks)

    def value(self, state: ArmState) -> FloatArray:
        """Concatenated values, shape (sum m_i,)."""
        return np.concatenate([np.atleast_1d(t.value(state)) for t in self.tasks])

    def jacobian(self, state: ArmState) -> FloatArray:
        """Stacked Jacobians, shape (sum m_i, n)."""
        return np.vstack([np.atleast_2d(t.jacobian(state)) for t in self.tasks])
