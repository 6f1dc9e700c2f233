"""Arm platform dynamics: the robot's joint controller as a first-order tracking lag.

The paper assumes q = q_des (the UR5's own dynamic controller tracks the reference
perfectly, Section 4.1). To see how a real joint controller's lag affects the set-based
behaviour, :func:`track_joints` lets q follow q_des with time constant tau:

    q_dot = (q_des - q) / tau,

integrated exactly over one sample (q_des held constant). tau = 0 gives q = q_des.
:class:`ArmPlant` is the platform contract's plant (:mod:`setbased.contract`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from setbased._validation import FloatArray, nonnegative_float, positive_float
from setbased.contract import ArmCommand, ArmObservation
from setbased.errors import InvalidParameterError

__all__ = ["ArmPlant", "ArmPlantState", "JointTrackingParams", "track_joints"]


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


@dataclass(frozen=True)
class ArmPlantState:
    """State of the arm plant.

    Attributes:
        q_rad: Measured joint angles [rad], shape (n,).
        q_des_rad: Joint reference [rad], shape (n,): the integral of the commanded velocity,
            which the robot's joint controller tracks (Fig. 4b).
    """

    q_rad: FloatArray
    q_des_rad: FloatArray


class ArmPlant:
    """The kinematic arm of the paper's Fig. 4b, with the optional first-order joint lag.

    ``step``: ``q_des += q_dot dt`` (the kinematic loop), then q follows q_des through
    :func:`track_joints` (q = q_des with ``time_constant_s = 0``, as in the paper).
    ``observe``: the controller sees the joint reference q_des (the loop is closed on q_des,
    Section 4.1); ``observe_measured=True`` shows it the measured q instead.

    Args:
        tracking: Joint tracking lag.
        observe_measured: Observe q instead of q_des.
    """

    def __init__(
        self,
        *,
        tracking: JointTrackingParams | None = None,
        observe_measured: bool = False,
    ) -> None:
        self.tracking = JointTrackingParams() if tracking is None else tracking
        self.observe_measured = bool(observe_measured)

    def step(self, state: ArmPlantState, command: ArmCommand, dt_s: float, /) -> ArmPlantState:
        """The state ``dt_s`` later under the joint-velocity command (pure)."""
        q_dot = np.asarray(command.q_dot_radps, dtype=np.float64)
        if q_dot.shape != state.q_des_rad.shape:
            raise InvalidParameterError(
                "command.q_dot_radps", q_dot.shape, f"must have shape {state.q_des_rad.shape}"
            )
        q_des = state.q_des_rad + q_dot * dt_s
        q = track_joints(state.q_rad, q_des, dt_s=dt_s, params=self.tracking)
        return ArmPlantState(q_rad=q, q_des_rad=q_des)

    def observe(self, state: ArmPlantState, t_s: float, /) -> ArmObservation:
        """The joint angles the controller sees (q_des, or q with ``observe_measured``)."""
        q = state.q_rad if self.observe_measured else state.q_des_rad
        return ArmObservation(t_s=t_s, q_rad=q)
