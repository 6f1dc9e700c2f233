"""Arm platform dynamics: the robot's joint controller as a first-order tracking lag.

The paper assumes q = q_des (the UR5's own dynamic controller tracks the reference
perfectly, Section 4.1). To see how a real joint controller's lag affects the set-based
behaviour, :func:`track_joints` lets q follow q_des with time constant tau:

    q_dot = (q_des - q) / tau,

integrated exactly over one sample (q_des held constant). tau = 0 gives q = q_des.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from setbased._validation import FloatArray, nonnegative_float, positive_float

__all__ = ["JointTrackingParams", "track_joints"]


@dataclass(frozen=True)
class JointTrackingParams:
    """Parameters of the joint tracking lag.

    Attributes:
        time_constant_s: tau [s]; 0 means perfect tracking (q = q_des, as in the paper).
    """

    time_constant_s: float = 0.0

    def __post_init__(self) -> None:
        nonnegative_float("time_constant_s", self.time_constant_s)


def track_joints(
    q: FloatArray, q_des: FloatArray, *, dt_s: float, params: JointTrackingParams
) -> FloatArray:
    """Joint angles one sample later under the first-order lag (pure; returns a new array).

    Args:
        q: Measured joint angles [rad], shape (n,).
        q_des: Reference joint angles [rad], shape (n,).
        dt_s: Sample time [s].
        params: Lag parameters.

    Returns:
        q at t + dt_s [rad], shape (n,).
    """
    dt = positive_float("dt_s", dt_s)
    tau = params.time_constant_s
    if tau == 0.0:
        same: FloatArray = q_des.copy()
        return same
    alpha = 1.0 - math.exp(-dt / tau)
    out: FloatArray = q + alpha * (q_des - q)
    return out
