"""The arm's kinematic controller: a task stack, a backend and joint-speed saturation.

``ArmController.step(q)`` evaluates the stack at q (one forward kinematics), selects the mode,
and scales the resulting q_dot to the joint-speed limits. The ``"reference"`` backend is the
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
from setbased.core.stack import ModeOrder, TaskStack
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError, SetbasedError, UnsafeStartError

__all__ = ["ArmController", "ArmStep", "Backend"]

log = logging.getLogger(__name__)

Backend = Literal["reference", "fast", "auto"]


@dataclass(frozen=True)
class ArmStep:
    """One controller step of the arm.

    Attributes:
        q_dot: Saturated joint velocity [rad/s], shape (n,).
        scale: Saturation factor in (0, 1].
        mode: Mode number (1 = all set-based tasks free; see :func:`setbased.core.mode_id`).
        frozen: Frozen flag per set-based task, shape (k,).
        set_values: sigma of each set-based task, shape (k,).
        set_rates: J sigma q_dot before saturation, shape (k,).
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
        band: Tangent-cone band epsilon [task units].
        mode_order: Mode selection policy.
        speed_limits_rps: Joint speed limits [rad/s], shape (n,); None disables saturation.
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
        mode_order: ModeOrder | str = ModeOrder.PAPER,
        speed_limits_rps: ArrayLike | None = None,
        backend: Backend = "reference",
    ) -> None:
        self.chain = chain
        self.stack: TaskStack[ArmState] = TaskStack(
            levels, chain.n, damping=damping, epsilon=band, mode_order=ModeOrder(mode_order)
        )
        self.speed_limits_rps = (
            None
            if speed_limits_rps is None
            else finite_array("speed_limits_rps", speed_limits_rps, (chain.n,))
        )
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

    def step(self, q: ArrayLike) -> ArmStep:
        """One step at joint angles ``q`` [rad], shape (n,)."""
        qv = np.ascontiguousarray(self.chain.check_q(q))
        if self._fast is not None:
            fast = self._fast
            fast.step_inplace(qv)
            raw = fast.q_dot.copy()
            frozen = fast.frozen.copy()
            values, rates = fast.values.copy(), fast.rates.copy()
            error, mode, fallback = fast.error.copy(), fast.mode, fast.fallback
        else:
            rec = self.stack.step(ArmState.compute(self.chain, qv))
            raw = rec.q_dot
            frozen = np.array(rec.frozen, dtype=np.bool_)
            values = np.array([s.value for s in rec.set_tasks])
            rates = np.array([s.rate for s in rec.set_tasks])
            error = np.concatenate(rec.equality_errors) if rec.equality_errors else np.zeros(0)
            mode, fallback = rec.mode, rec.fallback
        scale = 1.0
        if self.speed_limits_rps is not None:
            raw, scale = saturate_joint_speed(raw, self.speed_limits_rps)
        return ArmStep(
            q_dot=raw,
            scale=scale,
            mode=mode,
            frozen=frozen,
            set_values=values,
            set_rates=rates,
            equality_error=error,
            fallback=fallback,
        )
