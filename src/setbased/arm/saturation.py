"""Joint-speed saturation that keeps the direction of q_dot.

Clipping each joint separately would change the direction of the joint velocity and thereby
the task-space motion, including the zero rate that a frozen set-based task relies on. Scaling
the whole vector by one factor keeps every task rate's sign (a frozen task stays frozen, a
free task's rate shrinks but does not turn around).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array
from setbased.errors import InvalidParameterError

__all__ = ["Saturated", "saturate_joint_speed"]


class Saturated(NamedTuple):
    """A saturated joint velocity and the factor that was applied.

    Attributes:
        q_dot: Scaled joint velocity [rad/s], shape (n,).
        scale: Factor in (0, 1]; 1 when no joint exceeded its limit.
    """

    q_dot: FloatArray
    scale: float


def saturate_joint_speed(q_dot: ArrayLike, limits_rps: ArrayLike) -> Saturated:
    """Scale ``q_dot`` as a whole so that every |q_dot_i| <= limit_i.

    Args:
        q_dot: Joint velocity [rad/s], shape (n,).
        limits_rps: Positive speed limits [rad/s], shape (n,) (UR5: pi rad/s each, see
            :data:`setbased.arm.ur5.UR5_JOINT_SPEED_LIMITS_RPS`).

    Returns:
        :class:`Saturated` with the scaled velocity and the scale factor.

    Raises:
        InvalidParameterError: NaN/inf, mismatched shapes or a non-positive limit.
    """
    qd = finite_array("q_dot", q_dot, (None,))
    lim = finite_array("limits_rps", limits_rps, qd.shape)
    if np.any(lim <= 0.0):
        raise InvalidParameterError("limits_rps", limits_rps, "every limit must be positive")
    ratio = float(np.max(np.abs(qd) / lim)) if qd.size else 0.0
    if ratio <= 1.0:
        return Saturated(qd, 1.0)
    scale = 1.0 / ratio
    return Saturated(qd * scale, scale)
