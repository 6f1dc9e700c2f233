"""The arm's kinematic controller: a task stack, a backend and joint-speed saturation.

``ArmController.step(q)`` evaluates the stack at q (one forward kinematics), selects the mode,
and scales the resulting q_dot to the joint-speed limits (pi rad/s per joint, the UR5's, unless
given; ``speed_limits_rps=None`` turns saturation off). The recorded set-task rates are those of
the velocity actually applied (after saturation). The ``"reference"`` backend is the
platform-independent :class:`~setbased.core.stack.TaskStack`; ``"fast"`` is the numba kernel
of :mod:`setbased.arm.fast` (same numbers to rounding); ``"auto"`` uses the fast path when
numba is installed and the stack is one the kernel implements.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from setbased._validation import FloatArray, finite_array
from setbased.arm.dh import DHChain
from setbased.arm.fast import FastArmStep, numba_available, supports
from setbased.arm.kinematics import ArmState
from setbased.arm.saturation import saturate_joint_speed
from setbased.arm.ur5 import UR5_JOINT_SPEED_LIMITS_RPS
from setbased.core.stack import ModeOrder, TaskStack
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError, SetbasedError, UnsafeStartError

__all__ = ["DEFAULT_SPEED_LIMIT_RPS", "ArmController", "ArmStep", "Backend"]

log = logging.getLogger(__name__)

Backend = Literal["reference", "fast", "auto"]

#: Joint speed limit applied to every joint when none is given [rad/s] (the UR5's pi rad/s).
DEFAULT_SPEED_LIMIT_RPS = float(UR5_JOINT_SPEED_LIMITS_RPS[0])


@dataclass(frozen=True)
class ArmStep:
    """One controller step of the arm.

    Attributes:
        q_dot: Saturated joint velocity [rad/s], shape (n,).
        scale: Saturation factor in (0, 1].
        mode: Mode number (1 = all set-based tasks free; see :func:`setbased.core.mode_id`).
        frozen: Frozen flag per set-based task, shape (k,).
        set_values: sigma of each set-based task, shape (k,).
        set_rates: J sigma q_dot of the saturated (applied) q_dot, shape (k,).
        equality_error: sigma_tilde of the equality tasks, concatenated, shape (m,).
        fallback: True when the all-frozen fallback was used (see ``StackStep.fallback``).
    """

    q_dot: FloatArray
    scale: float
    mode: int
    frozen: NDArray[np.bool_]
    set_values: FloatArray
    set_rates: FloatArray
    equality_error: FloatArray
    fallback: bool


class ArmController:
    """Set-based kinematic controller of a DH chain.

    Args:
        chain: The manipulator.
        levels: Equality and set-based tasks over :class:`ArmState`, highest priority first.
        damping: mu of the damped pseudo-inverse.
        band: Tangent-cone band epsilon [task units]; every finite set must be wider than
            ``2 band``.
        dt_s: Control period [s] of the tangent cone's one-step prediction (see
            :class:`~setbased.core.stack.TaskStack`); None (or 0) disables it. A closed loop
            at rate f should pass ``1 / f``.
        mode_order: Mode selection policy.
        speed_limits_rps: Joint speed limits [rad/s], shape (n,) or one value for every
            joint; ``"default"`` is :data:`DEFAULT_SPEED_LIMIT_RPS` (the UR5's pi rad/s) for
            every joint; ``None`` disables saturation.
        backend: ``"reference"``, ``"fast"`` or ``"auto"``.

    Raises:
        InvalidParameterError: bad options; ``backend="fast"`` for an unsupported stack.
        SetbasedError: ``backend="fast"`` without numba.
    """

    def __init__(
        self,
        chain: DHChain,
        levels: Sequence[EqualityTask[ArmState] | SetBasedTask[ArmState]],
        *,
        damping: float = 1e-2,
        band: float = 5e-3,
        dt_s: float | None = None,
        mode_order: ModeOrder | str = ModeOrder.PAPER,
        speed_limits_rps: ArrayLike | Literal["default"] | None = "default",
        backend: Backend = "reference",
    ) -> None:
        self.chain = chain
        self.stack: TaskStack[ArmState] = TaskStack(
            levels,
            chain.n,
            damping=damping,
            epsilon=band,
            dt_s=dt_s,
            mode_order=ModeOrder(mode_order),
        )
        self.speed_limits_rps: FloatArray | None = None
        if isinstance(speed_limits_rps, str):
            if speed_limits_rps != "default":
                raise InvalidParameterError(
                    "speed_limits_rps", speed_limits_rps, "must be limits, 'default' or None"
                )
            self.speed_limits_rps = np.full(chain.n, DEFAULT_SPEED_LIMIT_RPS)
        elif speed_limits_rps is not None:
            limits = finite_array("speed_limits_rps", speed_limits_rps)
            if limits.ndim == 0:
                limits = np.full(chain.n, float(limits))
            if limits.shape != (chain.n,) or np.any(limits <= 0.0):
                raise InvalidParameterError(
                    "speed_limits_rps",
                    speed_limits_rps,
                    f"must be one positive value or {chain.n} positive values",
                )
            self.speed_limits_rps = limits
        if backend not in ("reference", "fast", "auto"):
            raise InvalidParameterError("backend", backend, "must be reference, fast or auto")
        self._fast: FastArmStep | None = None
        reason = supports(self.stack)
        if backend == "fast" and not numba_available():
            raise SetbasedError("backend 'fast' needs numba: pip install 'setbased[fast]'")
        if backend == "fast" and reason is not None:
            raise InvalidParameterError("backend", backend, reason)
        if backend != "reference" and reason is None and numba_available():
            self._fast = FastArmStep(chain, self.stack)
        self.backend: str = "fast" if self._fast is not None else "reference"
        log.debug("arm controller backend: %s", self.backend)

    @property
    def set_tasks(self) -> tuple[SetBasedTask[ArmState], ...]:
        """The set-based tasks in stack order."""
        return self.stack.set_tasks

    def check_start(self, q: ArrayLike) -> None:
        """Raise :class:`UnsafeStartError` when a high-priority set task is violated at q."""
        state = ArmState.compute(self.chain, q)
        for task, high in zip(self.stack.set_tasks, self.stack.high_priority):
            sigma = task.value(state)
            if high and not task.contains(sigma):
                raise UnsafeStartError(
                    f"{task.name}",
                    round(sigma, 6),
                    f"the start configuration violates the valid set [{task.lower}, {task.upper}]",
                )

    def reset(self) -> None:
        """Forget which set-based tasks were frozen (call before starting a new run)."""
        self.stack.reset()
        if self._fast is not None:
            self._fast.reset()

    def step(self, q: ArrayLike) -> ArmStep:
        """One step at joint angles ``q`` [rad], shape (n,)."""
        fast = self._fast
        limits = self.speed_limits_rps
        scale = 1.0
        if fast is not None:
            try:
                qv = np.ascontiguousarray(q, dtype=np.float64)
            except (TypeError, ValueError):
                qv = self.chain.check_q(q)  # raises, naming the field
            if qv.shape != (self.chain.n,):
                qv = self.chain.check_q(q)  # raises, naming the shape
            fast.step_inplace(qv)  # raises on NaN / inf
            raw, rates = fast.q_dot, fast.rates
            frozen, values = fast.frozen.copy(), fast.values.copy()
            error, mode, fallback = fast.error.copy(), fast.mode, fast.fallback
            if limits is not None:
                scale = fast.saturation_scale(limits)
        else:
            qv = self.chain.check_q(q)
            rec = self.stack.step(ArmState.compute(self.chain, qv))
            raw = rec.q_dot
            frozen = np.array(rec.frozen, dtype=np.bool_)
            values = np.array([s.value for s in rec.set_tasks])
            rates = np.array([s.rate for s in rec.set_tasks])
            error = np.concatenate(rec.equality_errors) if rec.equality_errors else np.zeros(0)
            mode, fallback = rec.mode, rec.fallback
            if limits is not None:
                scale = saturate_joint_speed(raw, limits).scale
        # The rates are linear in q_dot: scaling q_dot scales every J q_dot by the same factor.
        return ArmStep(
            q_dot=raw * scale,
            scale=scale,
            mode=mode,
            frozen=frozen,
            set_values=values,
            set_rates=rates * scale,
            equality_error=error,
            fallback=fallback,
        )
