"""A strict priority stack of equality and set-based tasks with tangent-cone mode selection.

With j set-based tasks there are 2^j modes: each set-based task is either *free* (left out of
the stack) or *frozen* (inserted at its priority as an equality task). Each step the modes are
tried in a fixed order (fewest frozen first, then priority order) and the first whose every
free set-based task passes the (discrete) tangent-cone test is used; the mode that freezes
every candidate always passes since it leaves no candidate free.

Only a task within its ``band`` of a bound can fail the band test (Algorithm 1, line 1), so
only those *candidates* are ever frozen: the search visits at most 2^c modes for c candidates
(generated lazily, fewest frozen first), and c is usually 0 or 1 however many set-based tasks
the stack holds.

Discrete time (extensions, each reachable as the paper's behaviour by an option)
------------------------------------------------------------------------------------
* **One-step prediction** (``dt_s``): a free task is admissible only if its value at the next
  sample also passes the band test: the linear ``sigma + sigma_dot dt`` (which also refuses a
  step that would jump across the set's complement) and, with a *predictor* (``predict``;
  automatic when the state is the joint vector itself), the task's value at the predicted next
  state ``predict(state, q_dot, dt_s)``, so curvature over a long step is seen. A task the
  selected velocity would carry into the band joins the candidates and the search is
  repeated.
* **Hold rule** (:class:`HoldRule`): the paper (eq. (4)) freezes a task with a zero rate;
  ``HoldRule.TRACK`` (the default) makes the frozen task track the inner edge of its band at
  the nearer bound (``sigma_min + band`` or ``sigma_max - band``) with its own gain, and with
  a predictor cancels the second-order drift of the step: the frozen task's reference is
  corrected until its *predicted* next value is the one the tracking law asks for.
* **Velocity limits** (``velocity_limits``): the whole velocity is scaled so every component
  is within its limit (keeps the direction, so every task rate keeps its sign); the scaled
  velocity is the one the tests and the prediction see.
* **Step guard**: with a predictor, if the final velocity would still carry a high-priority
  task that is inside its set out of it at the next sample, the velocity is halved (at most
  ``MAX_BACKTRACKS`` times, then zero), so a kinematic plant ``x+ = predict(x, q_dot, dt)``
  never leaves a high-priority set it starts in.

With one set-based task, ``band = 0``, no period and ``hold=HoldRule.PAPER``,
:func:`select_mode` without ``held`` is exactly Algorithm 2: mode 1 (free, eq. (3)) if it
passes the tangent cone, otherwise mode 2 (frozen, eq. (4)). :meth:`TaskStack.step` adds the
memory: a task frozen at the previous step is released only by Algorithm 2's exit condition
evaluated on the bound, which is where a frozen task sits in continuous time.
"""

from __future__ import annotations

import enum
import itertools
import logging
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import FrozenInstanceError, dataclass
from typing import TYPE_CHECKING, Any, Generic, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array, nonnegative_float, positive_float
from setbased.core.priority import PriorityLevel, solve_priority
from setbased.core.tangent_cone import (
    in_tangent_cone_band,
    in_tangent_cone_on_bound,
    near_bound,
)
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError

if TYPE_CHECKING:
    from setbased.core._compiled import CompiledStack, StackedSolver

__all__ = [
    "DEFAULT_HOLD_GAIN_PER_S",
    "EvaluatedStack",
    "HoldRule",
    "ModeOrder",
    "Predictor",
    "SetTaskStatus",
    "StackStep",
    "TaskStack",
    "candidate_modes",
    "mode_id",
    "saturation_scale",
    "select_mode",
    "solve_mode",
]

S = TypeVar("S")

log = logging.getLogger(__name__)

#: ``predict(state, q_dot, dt_s)``: the state one period later under ``q_dot``.
Predictor = Callable[[S, FloatArray, float], S]

#: Default gain of a frozen task tracking its hold value [1/s] (capped at ``1 / dt_s``).
DEFAULT_HOLD_GAIN_PER_S = 10.0

#: Fixed-point iterations of the drift correction of a frozen task (HoldRule.TRACK).
MAX_DRIFT_ITERATIONS = 8

#: Halvings of the velocity by the step guard before it gives up and holds still.
MAX_BACKTRACKS = 30


class ModeOrder(str, enum.Enum):
    """How to pick among the admissible modes.

    ``PAPER``: the first admissible mode in the order fewest-frozen-first, then priority order
    (the paper's and [18]'s rule). ``MIN_NORM``: the admissible mode with the smallest
    ``|q_dot|`` (ties broken by the paper's order). Freezing a task adds a projection, which
    rarely increases ``|q_dot|``; so with the equality tasks below the set-based tasks
    ``MIN_NORM`` usually picks the mode freezing every candidate, the most conservative one.
    It visits all 2^c modes of the c candidates.
    """

    PAPER = "paper"
    MIN_NORM = "min-norm"


class HoldRule(str, enum.Enum):
    """What a frozen set-based task asks for.

    ``PAPER``: a zero rate (eq. (4)); in discrete time a curved set drifts. ``TRACK``
    (extension, the default): the task tracks the inner edge of its band at the nearer bound
    with its gain ``hold_gain_per_s`` (so a task frozen early, by the prediction, settles on
    the band instead of staying where it was frozen), and with a predictor the drift of each step is
    cancelled.
    """

    PAPER = "paper"
    TRACK = "track"


@dataclass(frozen=True)
class SetTaskStatus:
    """A set-based task's state at one step: value, rate J q_dot, bounds and mode."""

    name: str
    value: float
    rate: float
    lower: float
    upper: float
    frozen: bool


class StackStep:
    """The result of one controller step (immutable).

    Attributes:
        q_dot: Joint (or generalised) velocity to apply, shape (n,) (after the velocity
            limits and the step guard).
        frozen: Which set-based tasks are frozen, in stack order.
        mode: Mode number ``1 + sum_k frozen_k 2^k`` (1 = all free; with one set-based task
            2 = frozen, as in the paper's Fig. 6).
        fallback: True when two or more set-based tasks were candidates and no mode with
            fewer frozen than all of them was admissible, so the last-resort mode (every
            candidate frozen) was used. With one candidate, freezing it is simply Algorithm
            2's mode 2 and is not counted as a fallback.
        modes_tried: Number of candidate modes solved this step.
        set_tasks: Status of each set-based task under ``q_dot`` (the compiled path builds
            these objects on first access only).
        equality_errors: sigma_tilde of each equality task, in stack order.
        scale: Factor in [0, 1] applied to the selected mode's velocity (velocity limits
            times the step guard's halvings).
        backtracks: Halvings made by the step guard (0 almost always).
    """

    __slots__ = (
        "_lazy",
        "_set_tasks",
        "backtracks",
        "equality_errors",
        "fallback",
        "frozen",
        "mode",
        "modes_tried",
        "q_dot",
        "scale",
    )

    q_dot: FloatArray
    frozen: tuple[bool, ...]
    mode: int
    fallback: bool
    modes_tried: int
    equality_errors: tuple[FloatArray, ...]
    scale: float
    backtracks: int
    _set_tasks: tuple[SetTaskStatus, ...] | None
    _lazy: tuple[TaskStack[object], FloatArray] | None

    def __init__(
        self,
        q_dot: FloatArray,
        frozen: tuple[bool, ...],
        mode: int,
        fallback: bool,
        modes_tried: int,
        set_tasks: tuple[SetTaskStatus, ...],
        equality_errors: tuple[FloatArray, ...],
        scale: float = 1.0,
        backtracks: int = 0,
    ) -> None:
        for name, value in (
            ("q_dot", q_dot),
            ("frozen", frozen),
            ("mode", mode),
            ("fallback", fallback),
            ("modes_tried", modes_tried),
            ("_set_tasks", set_tasks),
            ("equality_errors", equality_errors),
            ("scale", scale),
            ("backtracks", backtracks),
            ("_lazy", None),
        ):
            _set(self, name, value)

    @property
    def set_tasks(self) -> tuple[SetTaskStatus, ...]:
        """Status of each set-based task under ``q_dot``."""
        statuses = self._set_tasks
        if statuses is None:
            assert self._lazy is not None
            stack, record = self._lazy
            j = len(stack.set_tasks)
            n = record.shape[0] - 4 * j
            values, rates, lower, upper = record[n:].reshape(4, j).tolist()
            statuses = tuple(
                SetTaskStatus(
                    name=t.name,
                    value=values[k],
                    rate=rates[k],
                    lower=lower[k],
                    upper=upper[k],
                    frozen=self.frozen[k],
                )
                for k, t in enumerate(stack.set_tasks)
            )
            _set(self, "_set_tasks", statuses)
        return statuses

    def __setattr__(self, name: str, value: object) -> None:
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __repr__(self) -> str:
        return (
            f"StackStep(q_dot={self.q_dot!r}, frozen={self.frozen!r}, mode={self.mode!r}, "
            f"fallback={self.fallback!r}, modes_tried={self.modes_tried!r}, "
            f"set_tasks={self.set_tasks!r}, equality_errors={self.equality_errors!r}, "
            f"scale={self.scale!r}, backtracks={self.backtracks!r})"
        )


_new = object.__new__
_set = object.__setattr__


def _compiled_step(
    stack: TaskStack[Any],
    record: FloatArray,
    frozen: tuple[bool, ...],
    mask: int,
    errors: tuple[FloatArray, ...],
    fallback: bool,
    tried: int,
    scale: float,
    backtracks: int,
) -> StackStep:
    """A :class:`StackStep` from the compiled path's arrays; ``set_tasks`` built lazily
    (record = q_dot, values, rates, lower and upper bounds)."""
    out = _new(StackStep)
    _set(out, "q_dot", record[: stack.n])
    _set(out, "frozen", frozen)
    _set(out, "mode", 1 + mask)
    _set(out, "fallback", fallback)
    _set(out, "modes_tried", tried)
    _set(out, "_set_tasks", None)
    _set(out, "equality_errors", errors)
    _set(out, "scale", scale)
    _set(out, "backtracks", backtracks)
    _set(out, "_lazy", (stack, record))
    return out


@dataclass(frozen=True)
class EvaluatedStack:
    """Every task of a stack evaluated at one state (the input of mode selection).

    Attributes:
        kinds: ``"eq"`` or ``"set"`` per level, in priority order.
        jacobians: Per level, shape (m_i, n) (set-based tasks: (1, n)).
        references: Per level, shape (m_i,) (for set-based tasks unused).
        set_values: sigma of each set-based task, in stack order.
        set_lower, set_upper: Bounds of each set-based task.
        equality_errors: sigma_tilde of each equality task.
        set_names: Names of the set-based tasks.
        set_bands: Band of each set-based task [its unit]; empty means "use the ``band``
            argument of :func:`select_mode`".
    """

    kinds: tuple[str, ...]
    jacobians: tuple[FloatArray, ...]
    references: tuple[FloatArray, ...]
    set_values: tuple[float, ...]
    set_lower: tuple[float, ...]
    set_upper: tuple[float, ...]
    equality_errors: tuple[FloatArray, ...]
    set_names: tuple[str, ...]
    set_bands: tuple[float, ...] = ()


def mode_id(frozen: Sequence[bool]) -> int:
    """Mode number ``1 + sum_k frozen_k 2^k``."""
    return 1 + sum(1 << k for k, f in enumerate(frozen) if f)


def saturation_scale(q_dot: FloatArray, limits: FloatArray | None) -> float:
    """Factor in (0, 1] that brings every ``|q_dot_i|`` within ``limits_i`` (1 if none)."""
    if limits is None or q_dot.size == 0:
        return 1.0
    ratio = float(np.max(np.abs(q_dot) / limits))
    return 1.0 / ratio if ratio > 1.0 else 1.0


def _default_predict(state: object, q_dot: FloatArray, dt_s: float) -> object:
    return np.asarray(state, dtype=np.float64) + dt_s * q_dot


class TaskStack(Generic[S]):
    """An ordered task stack (highest priority first) with set-based mode selection.

    Set-based tasks placed before the first equality task are *high priority* (guaranteed to
    stay in their set); those after are *low priority* (satisfied when compatible with the
    equality tasks above them).

    The guarantee (measured in ``tests/core/test_guarantee.py``): with a period ``dt_s`` and a
    predictor that is the plant (``x+ = predict(x, q_dot, dt_s)``, as for a kinematic loop
    ``q+ = q + dt q_dot``), a high-priority set-based task that starts in its set stays in it
    at every sample, to floating-point rounding (1e-9 in the tests), for any gain, any damping
    and with or without velocity limits.

    Args:
        levels: Equality and set-based tasks in priority order.
        n: Number of degrees of freedom.
        damping: mu of the damped least-squares pseudo-inverse.
        band: Default tangent-cone band for the set-based tasks that do not give their own
            (``SetBasedTask(band=...)``), in each task's unit. Every finite set must be wider
            than twice its task's band.
        dt_s: Control period [s]: turns on the one-step prediction (a free task must not
            enter the band during the next step); ``None`` (or 0) leaves the plain band test.
        mode_order: :class:`ModeOrder` policy.
        hold: :class:`HoldRule` of a frozen task (``HoldRule.PAPER``: zero rate, eq. (4)).
        hold_gain_per_s: Default gain of a frozen task tracking its band edge [1/s];
            ``None`` gives ``min(DEFAULT_HOLD_GAIN_PER_S, 1 / dt_s)``. At most ``1 / dt_s``.
        velocity_limits: Limits of ``|q_dot_i|``, one value or shape (n,); the whole
            velocity is scaled (extension). ``None``: no limits.
        predict: ``predict(state, q_dot, dt_s) -> state`` one period later. ``None``: when the
            state is the velocity's own vector (a numpy array of shape (n,)) it is
            ``state + dt_s q_dot``; otherwise the linear prediction is used. ``"linear"``
            forces the linear prediction ``sigma + sigma_dot dt`` (and turns off the drift
            correction and the step guard, which need a predictor).
        backend: ``"compiled"`` (the default): the tasks are evaluated into one preallocated
            workspace and the whole mode selection (candidates, the lazy mode search, the
            tangent-cone tests, damped pseudo-inverses and null-space products, drift
            correction, step guard) runs in one numba call of :mod:`setbased.core._compiled`
            that returns to Python only to evaluate the tasks at a predicted state; the
            step's :class:`StackStep` builds ``set_tasks`` on first access. The same numbers
            as the reference to rounding (q_dot within 1e-12 and identical decisions at every
            step, ``tests/core/test_compiled.py``). An option or a task bound assigned after
            construction is read at the next step. More than 62 set-based tasks: the mode
            search stays in Python (logged). ``"numpy"``: the reference,
            :func:`solve_mode` / :func:`~setbased.core.priority.solve_priority`.
    """

    def __init__(
        self,
        levels: Sequence[EqualityTask[S] | SetBasedTask[S]],
        n: int,
        *,
        damping: float = 1e-2,
        band: float = 1e-3,
        dt_s: float | None = None,
        mode_order: ModeOrder | str = ModeOrder.PAPER,
        hold: HoldRule | str = HoldRule.TRACK,
        hold_gain_per_s: float | None = None,
        velocity_limits: ArrayLike | None = None,
        predict: Predictor[S] | Literal["linear"] | None = None,
        backend: Literal["compiled", "numpy"] = "compiled",
    ) -> None:
        if not levels:
            raise InvalidParameterError("levels", levels, "must hold at least one task")
        if n < 1:
            raise InvalidParameterError("n", n, "must be at least 1")
        names = [task.name for task in levels]
        if len(set(names)) != len(names):
            raise InvalidParameterError("levels", names, "task names must be unique")
        for task in levels:
            if not isinstance(task, (EqualityTask, SetBasedTask)):
                raise InvalidParameterError("levels", task, "must be EqualityTask or SetBasedTask")
        self.levels = tuple(levels)
        self.n = int(n)
        self.damping = nonnegative_float("damping", damping)
        self.band = nonnegative_float("band", band)
        self.dt_s = 0.0 if dt_s is None else nonnegative_float("dt_s", dt_s)
        self.mode_order = ModeOrder(mode_order)
        self.hold = HoldRule(hold)
        max_gain = 1.0 / self.dt_s if self.dt_s > 0.0 else math.inf
        if hold_gain_per_s is None:
            self.hold_gain_per_s = min(DEFAULT_HOLD_GAIN_PER_S, max_gain)
        else:
            self.hold_gain_per_s = positive_float("hold_gain_per_s", hold_gain_per_s)
        self.velocity_limits: FloatArray | None = None
        if velocity_limits is not None:
            limits = finite_array("velocity_limits", velocity_limits)
            if limits.ndim == 0:
                limits = np.full(self.n, float(limits))
            if limits.shape != (self.n,) or np.any(limits <= 0.0):
                raise InvalidParameterError(
                    "velocity_limits", velocity_limits, f"must be one or {self.n} positive values"
                )
            self.velocity_limits = limits
        self.predict = predict
        if backend not in ("compiled", "numpy"):
            raise InvalidParameterError("backend", backend, 'must be "compiled" or "numpy"')
        self.backend = backend
        self.set_tasks = tuple(t for t in levels if isinstance(t, SetBasedTask))
        self.equality_tasks = tuple(t for t in levels if isinstance(t, EqualityTask))
        self.bands = tuple(self.band if t.band is None else t.band for t in self.set_tasks)
        self.hold_gains = tuple(
            self.hold_gain_per_s if t.hold_gain_per_s is None else t.hold_gain_per_s
            for t in self.set_tasks
        )
        for task, band_k, gain_k in zip(self.set_tasks, self.bands, self.hold_gains):
            if task.upper - task.lower <= 2.0 * band_k:
                raise InvalidParameterError(
                    f"{task.name}.upper",
                    task.upper,
                    f"the set [{task.lower}, {task.upper}] must be wider than twice the "
                    f"tangent-cone band {band_k}",
                )
            if gain_k > max_gain * (1.0 + 1e-12):
                raise InvalidParameterError(
                    f"{task.name}.hold_gain_per_s",
                    gain_k,
                    f"must be at most 1 / dt_s = {max_gain:.6g} 1/s",
                )
        first_eq = next(
            (i for i, t in enumerate(levels) if isinstance(t, EqualityTask)), len(levels)
        )
        self._held: tuple[bool, ...] = (False,) * len(self.set_tasks)
        self.high_priority = tuple(
            i < first_eq for i, t in enumerate(levels) if isinstance(t, SetBasedTask)
        )
        self._set_levels = tuple(i for i, t in enumerate(levels) if isinstance(t, SetBasedTask))
        self._solver: StackedSolver | None = None
        self._compiled: CompiledStack | Literal[False] | None = None

    def evaluate(self, state: S) -> EvaluatedStack:
        """Evaluate every task at ``state``."""
        kinds: list[str] = []
        jacobians: list[FloatArray] = []
        references: list[FloatArray] = []
        values: list[float] = []
        errors: list[FloatArray] = []
        for task in self.levels:
            if isinstance(task, EqualityTask):
                error = task.error(state)
                kinds.append("eq")
                jacobians.append(np.atleast_2d(task.jacobian(state)))
                references.append(task.desired_rate + task.gain @ error)
                errors.append(error)
            else:
                kinds.append("set")
                jacobians.append(np.asarray(task.jacobian(state), dtype=np.float64).reshape(1, -1))
                references.append(np.zeros(1))
                values.append(float(task.value(state)))
        return EvaluatedStack(
            kinds=tuple(kinds),
            jacobians=tuple(jacobians),
            references=tuple(references),
            set_values=tuple(values),
            set_lower=tuple(t.lower for t in self.set_tasks),
            set_upper=tuple(t.upper for t in self.set_tasks),
            equality_errors=tuple(errors),
            set_names=tuple(t.name for t in self.set_tasks),
            set_bands=self.bands,
        )

    def __setattr__(self, name: str, value: object) -> None:
        # an option assigned after construction: the compiled workspace is rebuilt
        object.__setattr__(self, name, value)
        if name[0] != "_":
            self.__dict__["_compiled"] = None
            self.__dict__["_solver"] = None

    def __getstate__(self) -> dict[str, object]:
        # the compiled workspace holds views of its own buffers: rebuilt after unpickling
        state = dict(self.__dict__)
        state["_compiled"] = None
        state["_solver"] = None
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)

    def _compile(self) -> CompiledStack | Literal[False]:
        from setbased.core._compiled import MAX_SET_TASKS, CompiledStack

        if len(self.set_tasks) > MAX_SET_TASKS:
            log.info(
                "TaskStack: %d set-based tasks (more than %d): mode search in Python",
                len(self.set_tasks),
                MAX_SET_TASKS,
            )
            return False
        return CompiledStack(self)

    def reset(self) -> None:
        """Forget which set-based tasks were frozen (call before a new run)."""
        self._held = (False,) * len(self.set_tasks)

    def _predictor(self, state: S) -> Predictor[S] | None:
        if self.dt_s <= 0.0:
            return None
        if self.predict == "linear":
            return None
        if self.predict is not None:
            return self.predict
        if isinstance(state, np.ndarray) and state.shape == (self.n,):
            return _default_predict  # type: ignore[return-value]
        return None

    def hold_references(self, ev: EvaluatedStack) -> tuple[float, ...]:
        """The rate each set-based task asks for if frozen this step (0 under HoldRule.PAPER)."""
        if self.hold is HoldRule.PAPER:
            return (0.0,) * len(self.set_tasks)
        refs = []
        for k, sigma in enumerate(ev.set_values):
            lo, hi, band = ev.set_lower[k], ev.set_upper[k], self.bands[k]
            target = lo + band if sigma - lo <= hi - sigma else hi - band
            refs.append(self.hold_gains[k] * (target - sigma))
        return tuple(refs)

    def step(self, state: S) -> StackStep:
        """Evaluate the tasks at ``state`` and return the selected mode's velocity.

        The stack remembers which set-based tasks this step froze: a frozen task is released
        only when its free rate points back into its set (Algorithm 2's exit from mode 2);
        see :func:`select_mode`. :meth:`reset` forgets it.
        """
        predictor = self._predictor(state)
        if self.backend == "compiled":
            fast = self._compiled
            if fast is None:
                fast = self._compiled = self._compile()
            if fast is not False:
                done = fast.run(state, self._held, predictor)
                if done is not None:
                    self.__dict__["_held"] = done[1]
                    return _compiled_step(self, *done)
        ev = self.evaluate(state)
        next_values: Callable[[FloatArray], tuple[float, ...]] | None = None
        if predictor is not None:
            dt = self.dt_s
            tasks = self.set_tasks

            def next_values(q_dot: FloatArray) -> tuple[float, ...]:
                nxt = predictor(state, q_dot, dt)
                return tuple(float(t.value(nxt)) for t in tasks)

        refs = self.hold_references(ev)
        solver: Callable[[tuple[bool, ...], Sequence[float]], FloatArray] | None = None
        if self.backend == "compiled":
            if self._solver is None:
                from setbased.core._compiled import StackedSolver

                self._solver = StackedSolver(self._set_levels, self.damping, self.n)
            self._solver.load(ev.jacobians, ev.references)
            solver = self._solver.solve
        out = _select(
            ev,
            self.n,
            damping=self.damping,
            bands=self.bands,
            dt_s=self.dt_s,
            mode_order=self.mode_order,
            held=self._held,
            hold_refs=refs,
            limits=self.velocity_limits,
            next_values=next_values,
            high_priority=self.high_priority,
            cancel_drift=self.hold is HoldRule.TRACK,
            solver=solver,
        )
        self._held = out.frozen
        return out


def candidate_modes(candidates: Sequence[int]) -> Iterator[tuple[int, ...]]:
    """Subsets of ``candidates`` to freeze, fewest first, then in priority order (lazy)."""
    for size in range(len(candidates) + 1):
        yield from itertools.combinations(candidates, size)


def solve_mode(
    ev: EvaluatedStack,
    frozen: Sequence[bool],
    n: int,
    *,
    damping: float,
    hold_references: Sequence[float] | None = None,
) -> FloatArray:
    """q_dot of one mode: frozen set-based tasks enter at their priority as equality tasks.

    Args:
        ev: The evaluated stack.
        frozen: Frozen flag per set-based task.
        n: Degrees of freedom.
        damping: mu of the damped pseudo-inverse.
        hold_references: Rate each frozen task asks for (None: zero, eq. (4)).
    """
    levels: list[PriorityLevel] = []
    k = 0
    for kind, jac, ref in zip(ev.kinds, ev.jacobians, ev.references):
        if kind == "eq":
            levels.append(PriorityLevel(jac, ref))
        else:
            if frozen[k]:
                r = 0.0 if hold_references is None else float(hold_references[k])
                levels.append(PriorityLevel(jac, np.array([r])))
            k += 1
    return solve_priority(levels, n, damping=damping)


class _Mode:
    """One solved mode. ``nxt`` (the set-based tasks' values at the predicted next state) is
    computed on first use: a mode the linear tests already reject costs no prediction."""

    __slots__ = ("_next_values", "_nxt", "frozen", "q_dot", "raw", "scale")

    def __init__(
        self,
        frozen: tuple[bool, ...],
        raw: FloatArray,
        q_dot: FloatArray,
        scale: float,
        nxt: tuple[float, ...] | None = None,
        next_values: Callable[[FloatArray], tuple[float, ...]] | None = None,
    ) -> None:
        self.frozen, self.raw, self.q_dot, self.scale = frozen, raw, q_dot, scale
        self._nxt, self._next_values = nxt, next_values

    @property
    def nxt(self) -> tuple[float, ...] | None:
        if self._nxt is None and self._next_values is not None:
            self._nxt = self._next_values(self.q_dot)
        return self._nxt


def _select(
    ev: EvaluatedStack,
    n: int,
    *,
    damping: float,
    bands: Sequence[float],
    dt_s: float,
    mode_order: ModeOrder,
    held: Sequence[bool],
    hold_refs: Sequence[float],
    limits: FloatArray | None,
    next_values: Callable[[FloatArray], tuple[float, ...]] | None,
    high_priority: Sequence[bool],
    cancel_drift: bool,
    solver: Callable[[tuple[bool, ...], Sequence[float]], FloatArray] | None = None,
) -> StackStep:
    j = len(ev.set_values)
    set_jac = [jac[0] for kind, jac in zip(ev.kinds, ev.jacobians) if kind == "set"]
    solved: dict[tuple[bool, ...], _Mode] = {}

    def mode(frozen: tuple[bool, ...], offsets: Sequence[float] | None = None) -> _Mode:
        if offsets is None and frozen in solved:
            return solved[frozen]
        refs = hold_refs if offsets is None else [r + o for r, o in zip(hold_refs, offsets)]
        if solver is None:
            raw = solve_mode(ev, frozen, n, damping=damping, hold_references=refs)
        else:
            raw = solver(frozen, refs)
        scale = saturation_scale(raw, limits)
        q_dot = raw * scale if scale != 1.0 else raw
        out = _Mode(frozen, raw, q_dot, scale, next_values=next_values)
        if offsets is None:
            solved[frozen] = out
        return out

    def admissible(k: int, m: _Mode) -> bool:
        sigma, rate = ev.set_values[k], float(set_jac[k] @ m.q_dot)
        lo, hi, band = ev.set_lower[k], ev.set_upper[k], bands[k]
        if held[k] and not in_tangent_cone_on_bound(sigma, rate, lo, hi):
            return False
        if not in_tangent_cone_band(sigma, rate, lo, hi, band):
            return False
        if dt_s <= 0.0:
            return True
        # the linear prediction: catches a step that would jump across the set's complement
        if not in_tangent_cone_band(sigma + rate * dt_s, rate, lo, hi, band):
            return False
        # the exact prediction (with a predictor): catches the curvature of a long step
        return m.nxt is None or in_tangent_cone_band(m.nxt[k], rate, lo, hi, band)

    candidates = [
        k
        for k in range(j)
        if held[k] or near_bound(ev.set_values[k], ev.set_lower[k], ev.set_upper[k], bands[k])
    ]
    while True:
        chosen: _Mode | None = None
        smaller_admissible = False
        best_norm = math.inf
        for subset in candidate_modes(candidates):
            frozen = tuple(k in subset for k in range(j))
            m = mode(frozen)
            if not all(admissible(k, m) for k in candidates if not frozen[k]):
                continue
            if len(subset) < len(candidates):
                smaller_admissible = True
            if mode_order is ModeOrder.PAPER:
                chosen = m
                break
            norm = float(np.linalg.norm(m.q_dot))
            if norm < best_norm - 1e-15:
                best_norm, chosen = norm, m
        if chosen is None:  # pragma: no cover - the last subset leaves no candidate free
            raise RuntimeError("mode search found no admissible mode")
        late = [k for k in range(j) if k not in candidates and not admissible(k, chosen)]
        if not late:
            break
        candidates = sorted(candidates + late)
    fallback = len(candidates) >= 2 and not smaller_admissible
    final, backtracks = chosen, 0
    if next_values is not None:
        final = _cancel_drift(ev, chosen, mode, hold_refs, dt_s) if cancel_drift else chosen
        final, backtracks = _guard(ev, final, next_values, high_priority)
    frozen = chosen.frozen
    q_dot = final.q_dot
    statuses = tuple(
        SetTaskStatus(
            name=ev.set_names[k],
            value=ev.set_values[k],
            rate=float(set_jac[k] @ q_dot),
            lower=ev.set_lower[k],
            upper=ev.set_upper[k],
            frozen=frozen[k],
        )
        for k in range(j)
    )
    return StackStep(
        q_dot=q_dot,
        frozen=frozen,
        mode=mode_id(frozen),
        fallback=fallback,
        modes_tried=len(solved),
        set_tasks=statuses,
        equality_errors=ev.equality_errors,
        scale=final.scale,
        backtracks=backtracks,
    )


def _cancel_drift(
    ev: EvaluatedStack,
    chosen: _Mode,
    mode: Callable[[tuple[bool, ...], Sequence[float] | None], _Mode],
    hold_refs: Sequence[float],
    dt_s: float,
) -> _Mode:
    """Correct the frozen tasks' references until their predicted next value is the one the
    hold law asks for, ``sigma + dt s r`` (s = the velocity-limit scale); fixed point."""
    frozen = chosen.frozen
    if not any(frozen):
        return chosen
    offsets = [0.0] * len(frozen)
    m = chosen
    for _ in range(MAX_DRIFT_ITERATIONS):
        if m.nxt is None or m.scale <= 0.0:
            break
        worst = 0.0
        for k, f in enumerate(frozen):
            if not f:
                continue
            sigma = ev.set_values[k]
            drift = m.nxt[k] - (sigma + dt_s * m.scale * hold_refs[k])
            worst = max(worst, abs(drift) / (1.0 + abs(sigma)))
            offsets[k] -= drift / (dt_s * m.scale)
        if worst <= 1e-13:
            break
        m = mode(frozen, offsets)
    return m


def _guard(
    ev: EvaluatedStack,
    m: _Mode,
    next_values: Callable[[FloatArray], tuple[float, ...]],
    high_priority: Sequence[bool],
) -> tuple[_Mode, int]:
    """Halve the velocity while it would carry a high-priority task out of its set."""

    def leaves(nxt: tuple[float, ...]) -> bool:
        for k, value in enumerate(nxt):
            lo, hi = ev.set_lower[k], ev.set_upper[k]
            if high_priority[k] and lo <= ev.set_values[k] <= hi and not lo <= value <= hi:
                return True
        return False

    if m.nxt is None or not leaves(m.nxt):
        return m, 0
    q_dot, scale = m.q_dot, m.scale
    for halvings in range(1, MAX_BACKTRACKS + 1):
        q_dot, scale = 0.5 * q_dot, 0.5 * scale
        nxt = next_values(q_dot)
        if not leaves(nxt):
            return _Mode(m.frozen, m.raw, q_dot, scale, nxt), halvings
    zero = np.zeros_like(m.q_dot)
    return _Mode(m.frozen, m.raw, zero, 0.0, next_values(zero)), MAX_BACKTRACKS + 1


def select_mode(
    ev: EvaluatedStack,
    n: int,
    *,
    damping: float,
    band: float | None = None,
    dt_s: float = 0.0,
    mode_order: ModeOrder = ModeOrder.PAPER,
    held: Sequence[bool] | None = None,
) -> StackStep:
    """Mode selection over the 2^c modes of the c candidate set-based tasks (memoryless
    building block of :meth:`TaskStack.step`; frozen tasks get the paper's zero rate and the
    prediction is linear).

    Candidates are the tasks within their band of a bound. With ``dt_s > 0`` a free task is
    admissible only if both its value and its predicted next value ``sigma + sigma_dot dt``
    pass the band test (:func:`~setbased.core.tangent_cone.in_tangent_cone_discrete`); a task
    outside the candidate set that the selected velocity would carry into the band joins the
    candidates and the search is repeated (at most once per task).

    ``held`` flags the tasks frozen at the previous step: they are candidates, and one is
    released (left free) only if, besides the test above, its rate points back into the set
    from the nearer bound (:func:`~setbased.core.tangent_cone.in_tangent_cone_on_bound`, the
    exit condition of Algorithm 2's mode 2).

    Args:
        ev: The evaluated stack.
        n: Degrees of freedom.
        damping: mu of the damped pseudo-inverse.
        band: Tangent-cone band for every task; None uses ``ev.set_bands``.
        dt_s: Control period for the one-step prediction [s]; 0 disables it.
        mode_order: Selection policy.
        held: Frozen flags of the previous step (None: no memory).
    """
    j = len(ev.set_values)
    was_frozen = tuple(held) if held is not None else (False,) * j
    if len(was_frozen) != j:
        raise InvalidParameterError("held", held, f"must have one flag per set task ({j})")
    if band is not None:
        bands: tuple[float, ...] = (nonnegative_float("band", band),) * j
    elif len(ev.set_bands) == j:
        bands = ev.set_bands
    else:
        raise InvalidParameterError("band", band, "needed when the stack carries no bands")
    return _select(
        ev,
        n,
        damping=damping,
        bands=bands,
        dt_s=dt_s,
        mode_order=ModeOrder(mode_order),
        held=was_frozen,
        hold_refs=(0.0,) * j,
        limits=None,
        next_values=None,
        high_priority=(True,) * j,
        cancel_drift=False,
    )
