"""Set-based tasks of the arm: sphere, column and capsule obstacles, joint limits (Section 3).

An obstacle task's value is the distance from a point on the arm (the end effector by
default, or any :class:`~setbased.arm.kinematics.LinkPoint`) to the obstacle's core, with valid
set [R_s, inf) (eq. (5)). Every obstacle exposes ``clearance_m(state) = sigma - R_s``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array, positive_float, unit_vector
from setbased.arm.kinematics import ArmState, LinkPoint, end_effector
from setbased.core.tasks import SetBasedTask
from setbased.errors import InvalidParameterError

__all__ = ["CapsuleTask", "ColumnTask", "JointLimitTask", "ObstacleTask", "SphereTask"]

#: Distances below this are treated as zero when normalising a gradient [m].
_TINY_M = 1e-12


def _frozen(arr: FloatArray) -> FloatArray:
    arr.setflags(write=False)
    return arr


class ObstacleTask(SetBasedTask[ArmState]):
    """Common part of the obstacle tasks: watched point, safe radius, valid set [R_s, inf).

    The geometry is fixed at construction (its arrays are read-only), which is what lets the
    fast path copy it once.

    Args:
        name: Task label.
        radius_m: Safe radius R_s [m] (eq. (5), (26)).
        point: Point on the arm to keep away (default: end effector).
        band_m: Tangent-cone band [m]; None uses the stack's default.
    """

    def __init__(
        self, name: str, *, radius_m: float, point: LinkPoint | None, band_m: float | None = None
    ) -> None:
        radius = positive_float(f"{name}.radius_m", radius_m)
        super().__init__(name, lower=radius, upper=math.inf, band=band_m)
        self.radius_m = radius
        self.point = end_effector() if point is None else point

    def closest_point(self, p: FloatArray) -> FloatArray:
        """The point of the obstacle's core nearest to ``p`` [m], shape (3,)."""
        raise NotImplementedError

    def value(self, state: ArmState) -> float:
        """Distance sigma_a [m] from the watched point to the obstacle core."""
        p = state.point_position(self.point)
        return float(np.linalg.norm(p - self.closest_point(p)))

    def jacobian(self, state: ArmState) -> FloatArray:
        """d sigma_a / d q = (p - c)^T J_p / |p - c|, shape (n,) (eq. (7))."""
        p = state.point_position(self.point)
        diff = p - self.closest_point(p)
        dist = float(np.linalg.norm(diff))
        if dist < _TINY_M:
            return np.zeros(state.n)
        out: FloatArray = (diff / dist) @ state.point_jacobian(self.point)
        return out

    def clearance_m(self, state: ArmState) -> float:
        """sigma_a - R_s [m]; negative inside the safe set's complement."""
        return self.value(state) - self.radius_m


class SphereTask(ObstacleTask):
    """Spherical obstacle: sigma_a = |p_o - p| (eq. (6)), Jacobian eq. (7).

    Args:
        center_m: Obstacle centre p_o [m], shape (3,).
        radius_m: R_s [m].
        point: Watched point on the arm (default: end effector).
        name: Task label.
        band_m: Tangent-cone band [m]; None uses the stack's default.
    """

    def __init__(
        self,
        center_m: ArrayLike,
        *,
        radius_m: float,
        point: LinkPoint | None = None,
        name: str = "sphere",
        band_m: float | None = None,
    ) -> None:
        super().__init__(name, radius_m=radius_m, point=point, band_m=band_m)
        self.center_m = _frozen(finite_array(f"{name}.center_m", center_m, (3,)))

    def closest_point(self, p: FloatArray) -> FloatArray:
        """The centre p_o."""
        return self.center_m


class ColumnTask(ObstacleTask):
    """Infinite column: perpendicular distance from p to the line p_0 + a k (eq. (8)-(14)).

    The value is eq. (11) with alpha, beta, gamma of eq. (13), and the Jacobian eq. (12);
    for a unit ``a`` these equal |(I - a a^T)(p - p_0)| and its gradient. The line is
    infinite in both directions, as the paper's formulas are written.

    Args:
        point_m: A point p_0 on the axis [m], shape (3,) (eq. (24)).
        axis: Direction a (normalised; zero length is an error), shape (3,) (eq. (25)).
        radius_m: R_s [m] (eq. (26)).
        point: Watched point on the arm (default: end effector).
        name: Task label.
        band_m: Tangent-cone band [m]; None uses the stack's default.
    """

    def __init__(
        self,
        point_m: ArrayLike,
        axis: ArrayLike,
        *,
        radius_m: float,
        point: LinkPoint | None = None,
        name: str = "column",
        band_m: float | None = None,
    ) -> None:
        super().__init__(name, radius_m=radius_m, point=point, band_m=band_m)
        self.point_m = _frozen(finite_array(f"{name}.point_m", point_m, (3,)))
        self.axis = _frozen(unit_vector(f"{name}.axis", axis))

    def closest_point(self, p: FloatArray) -> FloatArray:
        """l(k_bar) with k_bar = (p - p_0) . a (eq. (10))."""
        k_bar = float((p - self.point_m) @ self.axis)
        out: FloatArray = self.point_m + self.axis * k_bar
        return out

    def value(self, state: ArmState) -> float:
        """sigma_a = sqrt(alpha^2 + beta^2 + gamma^2) (eq. (11), (13))."""
        abc = self._abc(state.point_position(self.point))
        return float(np.sqrt(abc @ abc))

    def jacobian(self, state: ArmState) -> FloatArray:
        """Eq. (12): (alpha (a_y J_x - a_x J_y) + beta (a_z J_x - a_x J_z)
        + gamma (a_z J_y - a_y J_z)) / sigma_a, shape (n,)."""
        abc = self._abc(state.point_position(self.point))
        sigma = float(np.sqrt(abc @ abc))
        if sigma < _TINY_M:
            return np.zeros(state.n)
        jx, jy, jz = state.point_jacobian(self.point)
        ax, ay, az = self.axis
        out: FloatArray = (
            abc[0] * (ay * jx - ax * jy)
            + abc[1] * (az * jx - ax * jz)
            + abc[2] * (az * jy - ay * jz)
        ) / sigma
        return out

    def _abc(self, p: FloatArray) -> FloatArray:
        """[alpha, beta, gamma] of eq. (13)."""
        dx, dy, dz = p - self.point_m
        ax, ay, az = self.axis
        return np.array([ay * dx - ax * dy, az * dx - ax * dz, az * dy - ay * dz])


class CapsuleTask(ObstacleTask):
    """Capped column with rounded ends: distance from p to the segment p_0 .. p_0 + a L.

    Equal to :class:`ColumnTask` beside the segment and to :class:`SphereTask` (centred at
    the nearer end) beyond it, so the safe set is a capsule of radius R_s.

    Args:
        point_m: Segment start p_0 [m], shape (3,).
        axis: Direction a from the start to the end (normalised), shape (3,).
        length_m: Segment length L > 0 [m].
        radius_m: R_s [m].
        point: Watched point on the arm (default: end effector).
        name: Task label.
        band_m: Tangent-cone band [m]; None uses the stack's default.
    """

    def __init__(
        self,
        point_m: ArrayLike,
        axis: ArrayLike,
        *,
        length_m: float,
        radius_m: float,
        point: LinkPoint | None = None,
        name: str = "capsule",
        band_m: float | None = None,
    ) -> None:
        super().__init__(name, radius_m=radius_m, point=point, band_m=band_m)
        self.point_m = _frozen(finite_array(f"{name}.point_m", point_m, (3,)))
        self.axis = _frozen(unit_vector(f"{name}.axis", axis))
        self.length_m = positive_float(f"{name}.length_m", length_m)

    def closest_point(self, p: FloatArray) -> FloatArray:
        """p_0 + a clip(k_bar, 0, L) (eq. (10) clipped to the segment)."""
        k_bar = min(max(float((p - self.point_m) @ self.axis), 0.0), self.length_m)
        out: FloatArray = self.point_m + self.axis * k_bar
        return out


class JointLimitTask(SetBasedTask[ArmState]):
    """Joint limit as a set-based task: sigma = q_i, valid set [lower, upper].

    Args:
        joint: Joint index 0..n-1.
        lower_rad: Lower limit [rad].
        upper_rad: Upper limit [rad].
        name: Task label (default ``"joint-limit-<joint+1>"``).
        band_rad: Tangent-cone band [rad]; None uses the stack's default.
    """

    def __init__(
        self,
        joint: int,
        *,
        lower_rad: float,
        upper_rad: float,
        name: str | None = None,
        band_rad: float | None = None,
    ) -> None:
        if joint < 0:
            raise InvalidParameterError("joint", joint, "must be a non-negative index")
        super().__init__(
            name or f"joint-limit-{joint + 1}", lower=lower_rad, upper=upper_rad, band=band_rad
        )
        self.joint = int(joint)

    def value(self, state: ArmState) -> float:
        """q_i [rad]."""
        if self.joint >= state.n:
            raise InvalidParameterError("joint", self.joint, f"must be below n = {state.n}")
        return float(state.q[self.joint])

    def jacobian(self, state: ArmState) -> FloatArray:
        """The unit row e_i, shape (n,)."""
        out = np.zeros(state.n)
        out[self.joint] = 1.0
        return out
