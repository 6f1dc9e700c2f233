"""The fast path: one arm controller step in a numba kernel, behind a small Python class.

:class:`FastArmStep` takes the same task objects as the reference
:class:`~setbased.core.stack.TaskStack` and computes the same step (to rounding), about ten
times faster. It supports a :class:`DHChain`, one :class:`PositionFovTask` and any number of
high-priority :class:`SphereTask`, :class:`ColumnTask`, :class:`CapsuleTask` and
:class:`JointLimitTask` with the paper's mode order, including the stack's one-step prediction
(``dt_s``) and its late candidates. numba is the optional extra
``setbased[fast]``; :func:`numba_available` says whether it can be used.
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
from setbased.core.stack import ModeOrder, TaskStack
from setbased.core.tasks import SetBasedTask
from setbased.errors import InvalidParameterError, SetbasedError

__all__ = ["FastArmStep", "numba_available", "supports"]

_KINDS = {SphereTask: 0, ColumnTask: 1, CapsuleTask: 2, JointLimitTask: 3}

#: Modes are int64 bit masks inside the kernel.
_MAX_SET_TASKS = 62


def numba_available() -> bool:
    """True when numba can be imported (the ``setbased[fast]`` extra is installed)."""
    return importlib.util.find_spec("numba") is not None


def _kernel() -> ModuleType:
    try:
        return importlib.import_module("setbased.arm._kernel")
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SetbasedError("the fast arm path needs numba: pip install 'setbased[fast]'") from exc


def supports(stack: TaskStack[ArmState]) -> str | None:
    """None when :class:`FastArmStep` can run ``stack``, else the reason it cannot."""
    levels = stack.levels
    if stack.mode_order is not ModeOrder.PAPER:
        return "the fast path implements only mode_order='paper'"
    eq = [t for t in levels if not isinstance(t, SetBasedTask)]
    if len(eq) != 1 or not isinstance(eq[0], PositionFovTask) or levels[-1] is not eq[0]:
        return "the fast path needs one PositionFovTask as the last (lowest) level"
    for task in levels[:-1]:
        if type(task) not in _KINDS:
            return f"set-based task {task.name!r} of type {type(task).__name__} is not supported"
    if len(levels) - 1 > _MAX_SET_TASKS:
        return f"the fast path handles at most {_MAX_SET_TASKS} set-based tasks"
    return None


class FastArmStep:
    """numba implementation of ``TaskStack.step(chain.state(q))`` for the arm stacks above.

    Args:
        chain: The DH chain.
        stack: The reference stack (its tasks and options are read once).

    Raises:
        InvalidParameterError: the stack is outside what the kernel implements.
        SetbasedError: numba is not installed.
    """

    def __init__(self, chain: DHChain, stack: TaskStack[ArmState]) -> None:
        reason = supports(stack)
        if reason is not None:
            raise InvalidParameterError("stack", [t.name for t in stack.levels], reason)
        self._k = _kernel()
        n = chain.n
        self.n = n
        eq = cast(PositionFovTask, stack.levels[-1])  # checked by supports()
        self._dh = np.ascontiguousarray(
            np.column_stack([chain.a_m, chain.alpha_rad, chain.d_m, chain.offset_rad])
        )
        self._eq = np.concatenate([eq.goal_m, eq.view_direction, [eq.epsilon]])
        self._gain = np.ascontiguousarray(eq.gain, dtype=np.float64)
        sets: Sequence[SetBasedTask[ArmState]] = stack.set_tasks
        self.set_names = tuple(t.name for t in sets)
        k = len(sets)
        self._kinds = np.zeros((k, 2), dtype=np.int64)
        self._geom = np.zeros((k, 12))
        for row, task in enumerate(sets):
            self._kinds[row, 0] = _KINDS[type(task)]
            self._geom[row, 10:12] = (task.lower, task.upper)
            if isinstance(task, JointLimitTask):
                if task.joint >= n:
                    raise InvalidParameterError(f"{task.name}.joint", task.joint, "out of range")
                self._kinds[row, 1] = task.joint
                continue
            task = cast(SphereTask | ColumnTask | CapsuleTask, task)  # checked by supports()
            link = n if task.point.link == -1 else int(task.point.link)
            if not 0 <= link <= n:
                raise InvalidParameterError(f"{task.name}.point.link", link, f"not in 0..{n}")
            self._kinds[row, 1] = link
            self._geom[row, 0:3] = task.point.offset_m
            if isinstance(task, SphereTask):
                self._geom[row, 3:6] = task.center_m
            else:
                self._geom[row, 3:6] = task.point_m
                self._geom[row, 6:9] = task.axis
            if isinstance(task, CapsuleTask):
                self._geom[row, 9] = task.length_m
        self._damping = float(stack.damping)
        self._band = float(stack.epsilon)
        self._dt = float(stack.dt_s)
        self.q_dot = np.zeros(n)
        self.values = np.zeros(k)
        self.rates = np.zeros(k)
        self.frozen: NDArray[np.bool_] = np.zeros(k, dtype=np.bool_)
        self._held: NDArray[np.bool_] = np.zeros(k, dtype=np.bool_)
        self.error = np.zeros(4)
        self.mode = 1
        self.fallback = False
        self.modes_tried = 0

    def reset(self) -> None:
        """Forget which tasks were frozen (as :meth:`TaskStack.reset`)."""
        self.frozen[:] = False

    def step_inplace(self, q: FloatArray) -> int:
        """Run one step at ``q`` (float64, shape (n,)); results land in this object's
        ``q_dot``, ``values``, ``rates``, ``frozen``, ``error`` arrays. Returns the mode.

        The tasks frozen by the previous call are held (released only when their free rate
        points back into the set), exactly as :meth:`TaskStack.step`.

        Raises:
            InvalidParameterError: q holds a NaN or an infinite value.
        """
        self._held[:] = self.frozen
        mode, fallback, tried = self._k.arm_step(
            q,
            self._dh,
            self._eq,
            self._gain,
            self._kinds,
            self._geom,
            self._damping,
            self._band,
            self._dt,
            self._held,
            self.q_dot,
            self.values,
            self.rates,
            self.frozen,
            self.error,
        )
        if mode == 0:
            raise InvalidParameterError("q", q, "must contain only finite values")
        self.mode = int(mode)
        self.fallback = bool(fallback)
        self.modes_tried = int(tried)
        return self.mode

    def saturation_scale(self, limits_rps: FloatArray) -> float:
        """Scale factor in (0, 1] of :func:`~setbased.arm.saturation.saturate_joint_speed`
        for the current ``q_dot`` and the limits [rad/s], shape (n,) (compiled)."""
        return float(self._k.saturation_scale(self.q_dot, limits_rps))

    def step(self, q: ArrayLike) -> FloatArray:
        """Copying convenience wrapper: q_dot [rad/s], shape (n,), for joint angles ``q``."""
        qv = np.ascontiguousarray(q, dtype=np.float64)
        if qv.shape != (self.n,):
            raise InvalidParameterError("q", q, f"must be {self.n} finite joint angles")
        self.step_inplace(qv)
        out: FloatArray = self.q_dot.copy()
        return out
