"""A strict priority stack of equality and set-based tasks with tangent-cone mode selection.

With j set-based tasks there are 2^j modes: each set-based task is either *free* (left out of
the stack) or *frozen* (inserted at its priority as an equality task whose desired value is its
current value and whose desired rate is zero, so it contributes only its null-space projector).
Each step the modes are tried in a fixed order (fewest frozen first, then priority order) and
the first whose every free set-based task passes the (discrete) tangent-cone test is used; the
all-frozen mode is the fallback, and it always passes since it leaves no task free.

Only a task within ``epsilon`` of a bound can fail the band test (Algorithm 1, line 1), so
only those *candidates* are ever frozen: the search visits at most 2^c modes for c candidates,
and c is usually 0 or 1 however many set-based tasks the stack holds. With a control period
``dt_s`` the test also looks one step ahead (``sigma + sigma_dot dt``); a task the selected
velocity would carry into the band becomes a candidate and the search is repeated, so fast
approaches freeze in time and a frozen task that drifts just past the band is not released
while it is still heading in.

With one set-based task, ``epsilon = 0``, no prediction and no memory (:func:`select_mode`
without ``held``), the search is exactly Algorithm 2: mode 1 (free, eq. (3)) if it passes the
tangent cone, otherwise mode 2 (frozen, eq. (4)). :meth:`TaskStack.step` adds the memory: a
task frozen at the previous step is released only by Algorithm 2's exit condition evaluated on
the bound, which is where a frozen task sits in continuous time.
"""

from __future__ import annotations

import enum
import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from setbased._validation import FloatArray, nonnegative_float
from setbased.core.priority import PriorityLevel, solve_priority
from setbased.core.tangent_cone import (
    in_tangent_cone_discrete,
    in_tangent_cone_on_bound,
    near_bound,
)
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError

__all__ = [
    "EvaluatedStack",
    "ModeOrder",
    "SetTaskStatus",
    "StackStep",
    "TaskStack",
    "candidate_modes",
    "mode_id",
    "select_mode",
    "solve_mode",
]

S = TypeVar("S")


class ModeOrder(str, enum.Enum):
    """How to pick among the admissible modes.

    ``PAPER``: the first admissible mode in the order fewest-frozen-first, then priority order
    (the paper's and [18]'s rule). ``MIN_NORM``: the admissible mode with the smallest
    ``|q_dot|`` (ties broken by the paper's order).
    """

    PAPER = "paper"
    MIN_NORM = "min-norm"


@dataclass(frozen=True)
class SetTaskStatus:
    """A set-based task's state at one step: value, rate J q_dot, bounds and mode."""

    name: str
    value: float
    rate: float
    lower: float
    upper: float
    frozen: bool


@dataclass(frozen=True)
class StackStep:
    """The result of one controller step.

    Attributes:
        q_dot: Joint (or generalised) velocity, shape (n,).
        frozen: Which set-based tasks are frozen, in stack order.
        mode: Mode number ``1 + sum_k frozen_k 2^k`` (1 = all free; with one set-based task
            2 = frozen, as in the paper's Fig. 6).
        fallback: True when two or more set-based tasks were candidates and every mode with
            fewer frozen failed the tangent cone, so the last-resort mode (every candidate
            frozen) was used. With one candidate, freezing it is simply Algorithm 2's mode 2
            and is not counted as a fallback.
        modes_tried: Number of candidate modes solved this step.
        set_tasks: Status of each set-based task under ``q_dot``.
        equality_errors: sigma_tilde of each equality task, in stack order.
    """

    q_dot: FloatArray
    frozen: tuple[bool, ...]
    mode: int
    fallback: bool
    modes_tried: int
    set_tasks: tuple[SetTaskStatus, ...]
    equality_errors: tuple[FloatArray, ...]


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
    """

    kinds: tuple[str, ...]
    jacobians: tuple[FloatArray, ...]
    references: tuple[FloatArray, ...]
    set_values: tuple[float, ...]
    set_lower: tuple[float, ...]
    set_upper: tuple[float, ...]
    equality_errors: tuple[FloatArray, ...]
    set_names: tuple[str, ...]


def mode_id(frozen: Sequence[bool]) -> int:
    """Mode number ``1 + sum_k frozen_k 2^k``."""
    return 1 + sum(1 << k for k, f in enumerate(frozen) if f)


class TaskStack(Generic[S]):
    """An ordered task stack (highest priority first) with set-based mode selection.

    Set-based tasks placed before the first equality task are *high priority* (guaranteed to
    stay in their set, up to ``epsilon``); those after are *low priority* (satisfied when
    compatible with the equality tasks above them).

    Args:
        levels: Equality and set-based tasks in priority order.
        n: Number of degrees of freedom.
        damping: mu of the damped least-squares pseudo-inverse.
        epsilon: Band of the discrete tangent cone [task units]; see
            :mod:`setbased.core.tangent_cone`. Every finite set must be wider than
            ``2 epsilon``, else the shrunk set is empty and the task could never be enforced.
        dt_s: Control period [s] for the one-step prediction of the discrete tangent cone
            (a free task must not enter the band during the next step); ``None`` (or 0)
            disables the prediction and leaves the plain band test.
        mode_order: :class:`ModeOrder` policy.
    """

    def __init__(
        self,
        levels: Sequence[EqualityTask[S] | SetBasedTask[S]],
        n: int,
        *,
        damping: float = 1e-2,
        epsilon: float = 1e-3,
        dt_s: float | None = None,
        mode_order: ModeOrder = ModeOrder.PAPER,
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
        self.epsilon = nonnegative_float("epsilon", epsilon)
        self.dt_s = 0.0 if dt_s is None else nonnegative_float("dt_s", dt_s)
        self.mode_order = ModeOrder(mode_order)
        self.set_tasks = tuple(t for t in levels if isinstance(t, SetBasedTask))
        self.equality_tasks = tuple(t for t in levels if isinstance(t, EqualityTask))
        for task in self.set_tasks:
            if task.upper - task.lower <= 2.0 * self.epsilon:
                raise InvalidParameterError(
                    f"{task.name}.upper",
                    task.upper,
                    f"the set [{task.lower}, {task.upper}] must be wider than twice the "
                    f"tangent-cone band epsilon = {self.epsilon}",
                )
        first_eq = (
            next(i for i, t in enumerate(levels) if isinstance(t, EqualityTask))
            if (self.equality_tasks)
            else len(levels)
        )
        self._held: tuple[bool, ...] = (False,) * len(self.set_tasks)
        self.high_priority = tuple(
            isinstance(t, SetBasedTask) and i < first_eq
            for i, t in enumerate(levels)
            if isinstance(t, SetBasedTask)
        )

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
        )

    def reset(self) -> None:
        """Forget which set-based tasks were frozen (call before a new run)."""
        self._held = (False,) * len(self.set_tasks)

    def step(self, state: S) -> StackStep:
        """Evaluate the tasks at ``state`` and return the selected mode's velocity.

        The stack remembers which set-based tasks this step froze: a frozen task is released
        only when its free rate points back into its set (Algorithm 2's exit from mode 2);
        see :func:`select_mode`. :meth:`reset` forgets it.
        """
        out = select_mode(
            self.evaluate(state),
            self.n,
            damping=self.damping,
            epsilon=self.epsilon,
            dt_s=self.dt_s,
            mode_order=self.mode_order,
            held=self._held,
        )
        self._held = out.frozen
        return out


def candidate_modes(candidates: Sequence[int]) -> Iterator[tuple[int, ...]]:
    """Subsets of ``candidates`` to freeze, fewest first, then in priority order."""
    for size in range(len(candidates) + 1):
        yield from itertools.combinations(candidates, size)


def solve_mode(ev: EvaluatedStack, frozen: Sequence[bool], n: int, *, damping: float) -> FloatArray:
    """q_dot of one mode: frozen set-based tasks enter at their priority with zero reference."""
    levels: list[PriorityLevel] = []
    k = 0
    for kind, jac, ref in zip(ev.kinds, ev.jacobians, ev.references):
        if kind == "eq":
            levels.append(PriorityLevel(jac, ref))
        else:
            if frozen[k]:
                levels.append(PriorityLevel(jac, np.zeros(1)))
            k += 1
    return solve_priority(levels, n, damping=damping)


def _search(
    ev: EvaluatedStack,
    n: int,
    candidates: Sequence[int],
    admissible: Callable[[int, FloatArray], bool],
    solved: dict[tuple[bool, ...], FloatArray],
    *,
    damping: float,
    mode_order: ModeOrder,
) -> tuple[tuple[tuple[bool, ...], FloatArray], bool]:
    """Try the modes over ``candidates``; returns ((frozen, q_dot), last_resort).

    ``solved`` caches each mode's velocity within one step (a repeated search after a late
    candidate joins does not solve the same mode twice).

    The last subset freezes every candidate: it has no free candidate left to fail, so the
    search always ends with an admissible mode. It is the pruned equivalent of the paper's
    all-frozen fallback (the non-candidates pass the tangent cone for any rate).
    """
    j = len(ev.set_values)
    subsets = list(candidate_modes(candidates))
    chosen: tuple[tuple[bool, ...], FloatArray] | None = None
    chosen_index = len(subsets) - 1
    best_norm = np.inf
    for index, subset in enumerate(subsets):
        frozen = tuple(k in subset for k in range(j))
        if frozen not in solved:
            solved[frozen] = solve_mode(ev, frozen, n, damping=damping)
        q_dot = solved[frozen]
        if not all(admissible(k, q_dot) for k in candidates if not frozen[k]):
            continue
        if mode_order is ModeOrder.PAPER:
            chosen, chosen_index = (frozen, q_dot), index
            break
        norm = float(np.linalg.norm(q_dot))
        if norm < best_norm - 1e-15:
            best_norm = norm
            chosen, chosen_index = (frozen, q_dot), index
    if chosen is None:  # pragma: no cover - unreachable, see the docstring
        raise RuntimeError("mode search found no admissible mode")
    return chosen, chosen_index == len(subsets) - 1


def select_mode(
    ev: EvaluatedStack,
    n: int,
    *,
    damping: float,
    epsilon: float,
    dt_s: float = 0.0,
    mode_order: ModeOrder = ModeOrder.PAPER,
    held: Sequence[bool] | None = None,
) -> StackStep:
    """Mode selection over the 2^c modes of the c candidate set-based tasks.

    Candidates are the tasks within ``epsilon`` of a bound. With ``dt_s > 0`` a free task is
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
        epsilon: Tangent-cone band.
        dt_s: Control period for the one-step prediction [s]; 0 disables it.
        mode_order: Selection policy.
        held: Frozen flags of the previous step (None: no memory).
    """
    j = len(ev.set_values)
    set_jac = [jac[0] for kind, jac in zip(ev.kinds, ev.jacobians) if kind == "set"]
    was_frozen = tuple(held) if held is not None else (False,) * j
    if len(was_frozen) != j:
        raise InvalidParameterError("held", held, f"must have one flag per set task ({j})")

    def admissible(k: int, q_dot: FloatArray) -> bool:
        sigma, rate = ev.set_values[k], float(set_jac[k] @ q_dot)
        lo, hi = ev.set_lower[k], ev.set_upper[k]
        if was_frozen[k] and not in_tangent_cone_on_bound(sigma, rate, lo, hi):
            return False
        return in_tangent_cone_discrete(sigma, rate, lo, hi, epsilon, dt_s)

    candidates = [
        k
        for k in range(j)
        if was_frozen[k] or near_bound(ev.set_values[k], ev.set_lower[k], ev.set_upper[k], epsilon)
    ]
    solved: dict[tuple[bool, ...], FloatArray] = {}
    while True:
        chosen, last_resort = _search(
            ev, n, candidates, admissible, solved, damping=damping, mode_order=mode_order
        )
        late = [k for k in range(j) if k not in candidates and not admissible(k, chosen[1])]
        if not late:
            break
        candidates = sorted(candidates + late)
    fallback = len(candidates) >= 2 and last_resort
    frozen, q_dot = chosen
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
    )
