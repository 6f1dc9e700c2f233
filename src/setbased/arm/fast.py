"""The fast path: one arm controller step in a numba kernel, behind a small Python class.

:class:`FastArmStep` takes the same task objects as the reference
:class:`~setbased.core.stack.TaskStack` and computes the same step (to rounding; the whole-run
agreement is tested in ``tests/arm/test_fast.py``). It supports a :class:`DHChain`, one
:class:`PositionFovTask` as the last level and any number of high-priority
:class:`SphereTask`, :class:`ColumnTask`, :class:`CapsuleTask` and :class:`JointLimitTask`
(exact types), with the paper's mode order, both hold rules, velocity limits, per-task bands,
and either the arm's exact predictor (:class:`ArmPredictor`) or the linear prediction.

What it reads when: the equality task's goal (``set_target``), view direction, gain, desired
rate and denominator offset are read live at every step, as the reference does; the obstacle
geometry (read-only arrays), the bounds, bands and gains of the set-based tasks and the stack's
options are read once at construction.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Sequence
from types import ModuleType
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from setbased._validation import FloatArray
from setbased.arm.dh import DHChain
from setbased.arm.kinematics import ArmState
from setbased.arm.obstacles import CapsuleTask, ColumnTask, JointLimitTask, SphereTask
from setbased.arm.tasks import PositionFovTask
from setbased.core.stack import HoldRule, ModeOrder, TaskStack
from setbased.core.tasks import SetBasedTask
from setbased.errors import InvalidParameterError, SetbasedError

__all__ = ["ArmPredictor", "FastArmStep", "numba_available", "supports"]

_KINDS = {SphereTask: 0, ColumnTask: 1, CapsuleTask: 2, JointLimitTask: 3}

#: Modes are int64 bit masks inside the kernel.
_MAX_SET_TASKS = 62


class ArmPredictor:
    """The arm's one-step predictor for :class:`TaskStack`: the kinematic loop
    ``q+ = q + dt q_dot`` evaluated by forward kinematics (exact for the kinematic plant).

    Args:
        chain: The DH chain.
    """

    def __init__(self, chain: DHChain) -> None:
        self.chain = chain

    def __call__(self, state: ArmState, q_dot: FloatArray, dt_s: float) -> ArmState:
        """The state one period later."""
        return ArmState.compute(self.chain, state.q + dt_s * q_dot)


def numba_available() -> bool:
    """True when numba can be imported (a required dependency; False only in a broken
    environment)."""
    return importlib.util.find_spec("numba") is not None


def _kernel() -> ModuleType:
    try:
        return importlib.import_module("setbased.arm._kernel")
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SetbasedError("the fast arm path needs numba: pip install numba") from exc


def supports(stack: TaskStack[ArmState], chain: DHChain | None = None) -> str | None:
    """None when :class:`FastArmStep` can run ``stack`` (on ``chain``), else the reason."""
    levels = stack.levels
    if stack.mode_order is not ModeOrder.PAPER:
        return "the fast path implements only mode_order='paper'"
    eq = [t for t in levels if not isinstance(t, SetBasedTask)]
    if len(eq) != 1 or type(eq[0]) is not PositionFovTask or levels[-1] is not eq[0]:
        return "the fast path needs one PositionFovTask as the last (lowest) level"
    for task in levels[:-1]:
        if type(task) not in _KINDS:
            return f"set-based task {task.name!r} of type {type(task).__name__} is not supported"
    if len(levels) - 1 > _MAX_SET_TASKS:
        return f"the fast path handles at most {_MAX_SET_TASKS} set-based tasks"
    predict = stack.predict
    if isinstance(predict, ArmPredictor):
        if chain is not None and predict.chain is not chain:
            return "the stack's ArmPredictor is for another chain"
    elif predict not in (None, "linear"):
        return "the fast path mirrors only the ArmPredictor or the linear prediction"
    if chain is not None:
        n = chain.n
        for task in levels[:-1]:
            if isinstance(task, JointLimitTask) and task.joint >= n:
                return f"{task.name}: joint {task.joint} is out of range for {n} joints"
            if isinstance(task, (SphereTask, ColumnTask, CapsuleTask)):
                link = n if task.point.link == -1 else int(task.point.link)
                if not 0 <= link <= n:
                    return f"{task.name}: point.link {task.point.link} not in -1, 0..{n}"
    return None


class FastArmStep:
    """numba implementation of ``TaskStack.step(ArmState.compute(chain, q))`` for the arm
    stacks above.

    Args:
        chain: The DH chain.
        stack: The reference stack (its set-based tasks and options are read once; its
            equality task at every step).

    Raises:
        InvalidParameterError: the stack is outside what the kernel implements.
        SetbasedError: numba is not installed.
    """

    def __init__(self, chain: DHChain, stack: TaskStack[ArmState]) -> None:
        reason = supports(stack, chain)
        if reason is not None:
            raise InvalidParameterError("stack", [t.name for t in stack.levels], reason)
        self._k = _kernel()  # a module: dropped by __getstate__, imported again on unpickling
        n = chain.n
        self.n = n
        self._eq_task = cast(PositionFovTask, stack.levels[-1])  # checked by supports()
        alpha = np.asarray(chain.alpha_rad, dtype=np.float64)
        self._dh = np.ascontiguousarray(
            np.column_stack(
                [chain.a_m, alpha, chain.d_m, chain.offset_rad, np.cos(alpha), np.sin(alpha)]
            )
        )
        sets: Sequence[SetBasedTask[ArmState]] = stack.set_tasks
        self.set_names = tuple(t.name for t in sets)
        k = len(sets)
        self._kinds = np.zeros((k, 2), dtype=np.int64)
        self._geom = np.zeros((k, 12))
        for row, task in enumerate(sets):
            self._kinds[row, 0] = _KINDS[type(task)]
            self._geom[row, 10:12] = (task.lower, task.upper)
            if isinstance(task, JointLimitTask):
                self._kinds[row, 1] = task.joint
                continue
            task = cast(SphereTask | ColumnTask | CapsuleTask, task)  # checked by supports()
            self._kinds[row, 1] = n if task.point.link == -1 else int(task.point.link)
            self._geom[row, 0:3] = task.point.offset_m
            if isinstance(task, SphereTask):
                self._geom[row, 3:6] = task.center_m
            else:
                self._geom[row, 3:6] = task.point_m
                self._geom[row, 6:9] = task.axis
            if isinstance(task, CapsuleTask):
                self._geom[row, 9] = task.length_m
        self._bands = np.array(stack.bands, dtype=np.float64).reshape(k)
        self._hold_gains = np.array(stack.hold_gains, dtype=np.float64).reshape(k)
        self._hold_track = stack.hold is HoldRule.TRACK
        self._exact = isinstance(stack.predict, ArmPredictor) and stack.dt_s > 0.0
        limits = stack.velocity_limits
        self._limits = np.zeros(0) if limits is None else np.ascontiguousarray(limits)
        self._high = np.array(stack.high_priority, dtype=np.bool_).reshape(k)
        self._damping = float(stack.damping)
        self._dt = float(stack.dt_s)
        has_limits = self._limits.shape[0] == n
        self._static = np.concatenate(
            [
                [self._damping, self._dt, float(self._hold_track), float(self._exact), n, k],
                [float(has_limits)],
                self._dh.reshape(-1),
                self._limits if has_limits else np.zeros(n),
                self._geom.reshape(-1),
                self._bands,
                self._hold_gains,
                self._high.astype(np.float64),
                self._kinds.reshape(-1).astype(np.float64),
            ]
        )
        self._k_tasks = k
        # the last step's record: (out = q_dot, error, values, rates; frozen; mode,
        # fallback, modes_tried, scale, backtracks); the attributes below read it
        self._out = np.zeros(n + 4 + 2 * k)
        self._out_size = n + 4 + 2 * k
        self.frozen: NDArray[np.bool_] = np.zeros(k, dtype=np.bool_)
        self._last: tuple[int, bool, int, float, int] = (1, False, 0, 1.0, 0)

    def __getstate__(self) -> dict[str, object]:
        # copy.deepcopy / pickle (a controller copied mid-run): the kernel module is not
        # picklable; everything else is plain arrays and numbers
        state = dict(self.__dict__)
        del state["_k"]
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._k = _kernel()

    @property
    def q_dot(self) -> FloatArray:
        """Joint velocity of the last step [rad/s], shape (n,)."""
        return self._out[: self.n]

    @property
    def error(self) -> FloatArray:
        """sigma_tilde of the equality task at the last step, shape (4,)."""
        return self._out[self.n : self.n + 4]

    @property
    def values(self) -> FloatArray:
        """sigma of each set-based task at the last step, shape (k,)."""
        return self._out[self.n + 4 : self.n + 4 + self._k_tasks]

    @property
    def rates(self) -> FloatArray:
        """J sigma q_dot of each set-based task at the last step, shape (k,)."""
        return self._out[self.n + 4 + self._k_tasks :]

    @property
    def mode(self) -> int:
        """Mode number of the last step."""
        return self._last[0]

    @property
    def fallback(self) -> bool:
        """True when the last step used the all-frozen fallback."""
        return self._last[1]

    @property
    def modes_tried(self) -> int:
        """Distinct modes solved in the last step."""
        return self._last[2]

    @property
    def scale(self) -> float:
        """Factor applied to the selected mode's velocity at the last step (velocity
        limits times the step guard's halvings)."""
        return self._last[3]

    @property
    def backtracks(self) -> int:
        """Halvings made by the step guard at the last step."""
        return self._last[4]

    def reset(self) -> None:
        """Forget which tasks were frozen (as :meth:`TaskStack.reset`)."""
        self.frozen = np.zeros(self._k_tasks, dtype=np.bool_)

    def step_inplace(self, q: FloatArray) -> int:
        """Run one step at ``q`` (float64, shape (n,)); results land in this object's
        ``q_dot``, ``values``, ``rates``, ``frozen``, ``error`` arrays. Returns the mode.

        The tasks frozen by the previous call are held (released only when their free rate
        points back into the set), exactly as :meth:`TaskStack.step`.

        Raises:
            InvalidParameterError: q holds a NaN or an infinite value.
        """
        self.step_fresh(q)
        return self.mode

    def step_fresh(
        self, q: FloatArray
    ) -> tuple[
        FloatArray,
        float,
        int,
        NDArray[np.bool_],
        FloatArray,
        FloatArray,
        FloatArray,
        bool,
        int,
        int,
    ]:
        """:meth:`step_inplace` into newly allocated arrays (a record the caller may keep):
        (q_dot, scale, mode, frozen, values, rates, error, fallback, backtracks, modes_tried).
        This object's ``q_dot``, ``frozen`` ... then refer to these arrays."""
        n, k = self.n, self._k_tasks
        out = np.empty(self._out_size)
        frozen = np.empty(k, dtype=np.bool_)
        # the previous step's flags are the held ones (a fresh array each step: never mutated)
        live, static = self._eq_task.live, self._static
        last = self._k.arm_step_packed(q, live, static, self.frozen, out, frozen)
        mode, fallback, tried, scale, backtracks = last
        if mode == 0:
            raise InvalidParameterError("q", q, "must contain only finite values")
        self.frozen, self._out, self._last = frozen, out, last
        return (
            out[:n],
            scale,
            mode,
            frozen,
            out[n + 4 : n + 4 + k],
            out[n + 4 + k :],
            out[n : n + 4],
            fallback,
            backtracks,
            tried,
        )

    def step(self, q: ArrayLike) -> FloatArray:
        """Copying convenience wrapper: q_dot [rad/s], shape (n,), for joint angles ``q``."""
        qv = np.ascontiguousarray(q, dtype=np.float64)
        if qv.shape != (self.n,):
            raise InvalidParameterError("q", q, f"must be {self.n} finite joint angles")
        self.step_inplace(qv)
        out: FloatArray = self.q_dot.copy()
        return out
