"""The arm's kinematic controller: a task stack, a backend and joint-speed saturation.

``ArmController.step(ArmObservation) -> (ArmCommand, ArmStep)`` is the platform contract
(:mod:`setbased.contract`); :meth:`ArmController.compute` is the same step on bare joint
angles. Each step evaluates the stack at q (one forward kinematics), selects the mode, and
scales the velocity as a whole to the joint-speed limits (pi rad/s per joint, the UR5's, unless
given; ``speed_limits_rps=None`` turns saturation off). The saturation is part of the stack
step (:class:`~setbased.core.stack.TaskStack` ``velocity_limits``), so the tangent-cone test,
the one-step prediction and the step guard see the velocity actually applied: a saturated
step cannot carry a frozen task out of its set. The recorded set-task rates are those of the
applied velocity.

Backends: ``"reference"`` is the platform-independent :class:`TaskStack`; ``"fast"`` is the
numba kernel of :mod:`setbased.arm.fast` (same numbers to rounding); ``"auto"`` (the default)
uses the fast path whenever the kernel implements the stack and logs why when it does not.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import fields
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from setbased._validation import FloatArray, finite_array
from setbased.arm.dh import DHChain
from setbased.arm.fast import ArmPredictor, FastArmStep, numba_available, supports
from setbased.arm.kinematics import ArmState
from setbased.arm.ur5 import UR5_JOINT_SPEED_LIMITS_RPS
from setbased.contract import ArmCommand, ArmObservation
from setbased.core.stack import HoldRule, ModeOrder, TaskStack
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError, SetbasedError, UnsafeStartError

__all__ = ["DEFAULT_SPEED_LIMIT_RPS", "ArmController", "ArmStep", "Backend"]

log = logging.getLogger(__name__)

Backend = Literal["reference", "fast", "auto"]

#: Joint speed limit applied to every joint when none is given [rad/s] (the UR5's pi rad/s).
DEFAULT_SPEED_LIMIT_RPS = float(UR5_JOINT_SPEED_LIMITS_RPS[0])


class ArmStep(NamedTuple):
    """One controller step of the arm (a NamedTuple: cheap to build at 1 kHz).

    Attributes:
        q_dot: Applied (saturated) joint velocity [rad/s], shape (n,).
        scale: Factor in [0, 1] applied to the selected mode's velocity (saturation times the
            step guard's halvings).
        mode: Mode number (1 = all set-based tasks free; see :func:`setbased.core.mode_id`).
        frozen: Frozen flag per set-based task, shape (k,).
        set_values: sigma of each set-based task, shape (k,).
        set_rates: J sigma q_dot of the applied q_dot, shape (k,).
        equality_error: sigma_tilde of the equality tasks, concatenated, shape (m,).
        fallback: True when the all-frozen fallback was used (see ``StackStep.fallback``).
        backtracks: Halvings made by the step guard (see :mod:`setbased.core.stack`).
        modes_tried: Distinct modes solved in the step.
    """

    q_dot: FloatArray
    scale: float
    mode: int
    frozen: NDArray[np.bool_]
    set_values: FloatArray
    set_rates: FloatArray
    equality_error: FloatArray
    fallback: bool
    backtracks: int = 0
    modes_tried: int = 1


_FLOAT64 = np.dtype(np.float64)

#: ``ArmStep`` from the fast path's field tuple (tuple.__new__ skips the keyword handling of
#: the NamedTuple constructor; the fields are those of ``FastArmStep.step_fresh``).
_record: Callable[[type[ArmStep], tuple[object, ...]], ArmStep] = tuple.__new__

_new = object.__new__
_set = object.__setattr__
#: ArmCommand's dataclass __init__ only stores its one field: filled directly (a third of the
#: cost at 1 kHz) unless the contract's class ever validates (gains a ``__post_init__``).
_DIRECT_COMMAND = not hasattr(ArmCommand, "__post_init__") and [
    f.name for f in fields(ArmCommand)
] == ["q_dot_radps"]


def _command(q_dot: FloatArray) -> ArmCommand:
    """``ArmCommand(q_dot_radps=q_dot)``."""
    if _DIRECT_COMMAND:
        command = _new(ArmCommand)
        _set(command, "q_dot_radps", q_dot)
        return command
    return ArmCommand(q_dot_radps=q_dot)  # pragma: no cover - depends on the contract


class ArmController:
    """Set-based kinematic controller of a DH chain (the platform contract's arm controller).

    Args:
        chain: The manipulator.
        levels: Equality and set-based tasks over :class:`ArmState`, highest priority first.
        damping: mu of the damped pseudo-inverse.
        band: Default tangent-cone band for the set-based tasks without their own
            (``band_m`` of an obstacle [m], ``band_rad`` of a joint limit [rad]); every
            finite set must be wider than twice its band.
        dt_s: Control period [s]: turns on the one-step prediction with the arm's exact
            predictor (:class:`~setbased.arm.fast.ArmPredictor`), the drift correction and the
            step guard (see :class:`~setbased.core.stack.TaskStack`); None (or 0) disables
            them. A closed loop at rate f should pass ``1 / f``.
        mode_order: Mode selection policy.
        hold: :class:`~setbased.core.stack.HoldRule` (``"paper"``: zero rate, eq. (4)).
        speed_limits_rps: Joint speed limits [rad/s], shape (n,) or one value for every
            joint; ``"default"`` is :data:`DEFAULT_SPEED_LIMIT_RPS` (the UR5's pi rad/s) for
            every joint; ``None`` disables saturation.
        backend: ``"auto"`` (fast whenever supported), ``"reference"`` or ``"fast"``.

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
        hold: HoldRule | str = HoldRule.TRACK,
        speed_limits_rps: ArrayLike | Literal["default"] | None = "default",
        backend: Backend = "auto",
    ) -> None:
        self.chain = chain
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
        self.stack: TaskStack[ArmState] = TaskStack(
            levels,
            chain.n,
            damping=damping,
            band=band,
            dt_s=dt_s,
            mode_order=ModeOrder(mode_order),
            hold=HoldRule(hold),
            velocity_limits=self.speed_limits_rps,
            predict=ArmPredictor(chain) if dt_s else None,
        )
        if backend not in ("reference", "fast", "auto"):
            raise InvalidParameterError("backend", backend, "must be reference, fast or auto")
        self._fast: FastArmStep | None = None
        reason = supports(self.stack, chain)
        if backend == "fast" and not numba_available():
            raise SetbasedError("backend 'fast' needs numba: pip install numba")
        if backend == "fast" and reason is not None:
            raise InvalidParameterError("backend", backend, reason)
        if backend != "reference":
            if reason is None and numba_available():
                self._fast = FastArmStep(chain, self.stack)
            else:
                log.info("arm controller: reference path (%s)", reason or "numba missing")
        self.backend: str = "fast" if self._fast is not None else "reference"
        self._shape = (chain.n,)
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

    def step(self, observation: ArmObservation, /) -> tuple[ArmCommand, ArmStep]:
        """One control period (the platform contract): the joint-velocity command and the
        record of the decision, for the observed joint angles."""
        if not isinstance(observation, ArmObservation):
            raise InvalidParameterError(
                "observation", type(observation).__name__, "must be an ArmObservation"
            )
        out = self.compute(observation.q_rad)
        return _command(out[0]), out

    def compute(self, q: ArrayLike) -> ArmStep:
        """One step at joint angles ``q`` [rad], shape (n,) (same as :meth:`step`)."""
        fast = self._fast
        if fast is not None:
            if not (
                type(q) is np.ndarray
                and q.dtype is _FLOAT64
                and q.shape == self._shape
                and q.flags.c_contiguous
            ):
                q = np.ascontiguousarray(self.chain.check_q(q))  # raises, naming the field
            return _record(ArmStep, fast.step_fresh(q))  # raises on NaN / inf
        qv = self.chain.check_q(q)
        rec = self.stack.step(ArmState.compute(self.chain, qv))
        return ArmStep(
            q_dot=rec.q_dot,
            scale=rec.scale,
            mode=rec.mode,
            frozen=np.array(rec.frozen, dtype=np.bool_),
            set_values=np.array([s.value for s in rec.set_tasks]),
            set_rates=np.array([s.rate for s in rec.set_tasks]),
            equality_error=np.concatenate(rec.equality_errors)
            if rec.equality_errors
            else np.zeros(0),
            fallback=rec.fallback,
            backtracks=rec.backtracks,
            modes_tried=rec.modes_tried,
        )
