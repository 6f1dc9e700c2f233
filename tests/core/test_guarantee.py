"""The core guarantee: a high-priority set-based task that starts in its set stays in it.

Stated in the README and docs/method.md: with a control period dt_s and the plant
``q+ = q + dt q_dot`` (the default predictor of a stack whose state is q), the value of every
high-priority set-based task stays in [lower, upper] at every sample, to 1e-9, for gains up to
the documented maximum (lambda dt <= 1), any damping, with and without velocity limits.
Each property test counts the examples that actually reached a bound (a frozen task) and fails
unless every example did.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from setbased._validation import FloatArray
from setbased.core import EqualityTask, SetBasedTask, TaskStack

#: Tolerance of the discrete-time guarantee (floating-point rounding of sigma(q+)).
TOLERANCE = 1e-9

DT_S = 0.01


class Position(EqualityTask[FloatArray]):
    """sigma = q (a point robot in R^3)."""

    def __init__(self, goal: FloatArray, gain: float) -> None:
        super().__init__("position", desired=goal, gain=gain)

    def value(self, state: FloatArray) -> FloatArray:
        return state.copy()

    def jacobian(self, state: FloatArray) -> FloatArray:
        return np.eye(3)


class InsideBall(SetBasedTask[FloatArray]):
    """|q - c| in [0, R] (curved, upper bound)."""

    def __init__(self, centre: FloatArray, radius: float, band: float) -> None:
        super().__init__("ball", lower=0.0, upper=radius, band=band)
        self.centre = centre

    def value(self, state: FloatArray) -> float:
        return float(np.linalg.norm(state - self.centre))

    def jacobian(self, state: FloatArray) -> FloatArray:
        d = state - self.centre
        return np.asarray(d / max(float(np.linalg.norm(d)), 1e-12))


class OutsideSphere(InsideBall):
    """|q - c| in [R, inf) (curved, lower bound)."""

    def __init__(self, centre: FloatArray, radius: float, band: float) -> None:
        SetBasedTask.__init__(self, "sphere", lower=radius, upper=math.inf, band=band)
        self.centre = centre


class Slab(SetBasedTask[FloatArray]):
    """a . q in [lo, hi] (flat, both bounds)."""

    def __init__(self, normal: FloatArray, lo: float, hi: float, band: float) -> None:
        super().__init__("slab", lower=lo, upper=hi, band=band)
        self.normal = normal

    def value(self, state: FloatArray) -> float:
        return float(self.normal @ state)

    def jacobian(self, state: FloatArray) -> FloatArray:
        return self.normal


class Interval(SetBasedTask[FloatArray]):
    """q_i in [lo, hi] (a joint interval)."""

    def __init__(self, index: int, lo: float, hi: float, band: float) -> None:
        super().__init__("joint", lower=lo, upper=hi, band=band)
        self.index = index

    def value(self, state: FloatArray) -> float:
        return float(state[self.index])

    def jacobian(self, state: FloatArray) -> FloatArray:
        row = np.zeros(3)
        row[self.index] = 1.0
        return row


@dataclass
class Outcome:
    worst_excess: float
    froze: bool
    saturated_while_frozen: bool


def _run(
    task: SetBasedTask[FloatArray],
    q0: FloatArray,
    goal: FloatArray,
    *,
    gain: float,
    damping: float,
    limit: float | None,
    steps: int = 150,
    **options: object,
) -> Outcome:
    stack = TaskStack(
        [task, Position(goal, gain)],
        3,
        damping=damping,
        dt_s=DT_S,
        velocity_limits=limit,
        **options,  # type: ignore[arg-type]
    )
    q = q0.copy()
    worst, froze, sat = 0.0, False, False
    for _ in range(steps):
        out = stack.step(q)
        froze |= out.frozen[0]
        sat |= out.frozen[0] and out.scale < 1.0
        q = q + DT_S * out.q_dot
        sigma = task.value(q)
        worst = max(worst, task.lower - sigma, sigma - task.upper)
    return Outcome(worst, froze, sat)


unit = (
    st.tuples(*[st.floats(-1.0, 1.0)] * 3)
    .filter(lambda v: np.linalg.norm(v) > 0.2)
    .map(lambda v: np.array(v) / np.linalg.norm(v))
)
gains = st.floats(0.5, 1.0 / DT_S)  # the documented maximum: lambda dt <= 1
dampings = st.sampled_from([0.0, 1e-4, 1e-3, 1e-2, 1e-1])
limits = st.one_of(st.none(), st.floats(0.2, 5.0))
bands = st.sampled_from([0.0, 1e-4, 1e-3, 1e-2])

_SETTINGS = settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)


class _Count:
    def __init__(self) -> None:
        self.examples = 0
        self.frozen = 0
        self.saturated = 0

    def add(self, out: Outcome) -> None:
        assert out.worst_excess <= TOLERANCE, out
        self.examples += 1
        self.frozen += out.froze
        self.saturated += out.saturated_while_frozen


@pytest.mark.parametrize("kind", ["inside-ball", "outside-sphere", "slab", "interval"])
def test_high_priority_task_stays_in_its_set(kind: str) -> None:
    count = _Count()

    @_SETTINGS
    @given(direction=unit, gain=gains, damping=dampings, limit=limits, band=bands)
    def prop(
        direction: FloatArray, gain: float, damping: float, limit: float | None, band: float
    ) -> None:
        if kind == "inside-ball":  # goal outside the ball: the upper bound is reached
            task: SetBasedTask[FloatArray] = InsideBall(np.zeros(3), 1.0, band)
            perp = np.cross(direction, [0.3, -0.5, 0.8])
            perp /= max(float(np.linalg.norm(perp)), 1e-9)
            q0, goal = 0.9 * direction, 3.0 * (direction + 0.8 * perp)
        elif kind == "outside-sphere":  # goal behind the sphere: the lower bound is reached
            task = OutsideSphere(np.zeros(3), 0.5, band)
            q0, goal = 0.6 * direction, -1.5 * direction + 0.05
        elif kind == "slab":  # both bounds: start near one, goal beyond the other or this one
            normal = direction
            task = Slab(normal, -0.3, 0.3, band)
            side = 1.0 if gain > 50.0 else -1.0
            q0 = 0.1 * side * normal + np.cross(normal, [0.3, 0.1, 0.2])
            goal = side * 1.5 * normal + np.array([0.5, -0.5, 0.5])
        else:
            task = Interval(0, -0.4, 0.4, band)
            side = 1.0 if direction[0] > 0 else -1.0
            q0 = np.array([0.3 * side, 0.0, 0.0])
            goal = np.array([2.0 * side, 1.0, -1.0]) + direction
        count.add(_run(task, q0, goal, gain=gain, damping=damping, limit=limit))

    prop()
    assert count.examples >= 18
    assert count.frozen == count.examples  # every example reached a bound
    assert count.saturated >= 2  # and some were frozen under saturation


def test_ball_reproducer_of_issue_7() -> None:
    """The issue's reproducer: inside a ball, position -> (0, 3, 0.2) at gain 20, band 1e-3,
    dt 0.01 (1000 of its 3000 steps). The paper's rule (zero rate, linear prediction) drifts
    out (81 mm after 3000 steps); the default ends on the band edge, never outside."""
    task = InsideBall(np.zeros(3), 1.0, 1e-3)
    goal, q0 = np.array([0.0, 3.0, 0.2]), np.array([0.9, 0.0, 0.0])
    for gain in (5.0, 20.0):
        out = _run(task, q0, goal, gain=gain, damping=1e-2, limit=None, steps=1000)
        assert out.froze
        assert out.worst_excess <= TOLERANCE
    paper = _run(
        task,
        q0,
        goal,
        gain=20.0,
        damping=1e-2,
        limit=None,
        steps=1000,
        hold="paper",
        predict="linear",
    )
    assert paper.worst_excess > 0.05  # the reproducer still reproduces with the paper's rule


def test_ball_reproducer_converges_to_the_band_edge() -> None:
    task = InsideBall(np.zeros(3), 1.0, 1e-3)
    stack = TaskStack([task, Position(np.array([0.0, 3.0, 0.2]), 20.0)], 3, dt_s=DT_S, band=1e-3)
    q = np.array([0.9, 0.0, 0.0])
    for _ in range(3000):
        q = q + DT_S * stack.step(q).q_dot
    assert np.linalg.norm(q) == pytest.approx(1.0 - 1e-3, abs=1e-9)
    # the nearest point of the shrunk ball to the goal
    expected = (1.0 - 1e-3) * np.array([0.0, 3.0, 0.2]) / math.hypot(3, 0.2)
    np.testing.assert_allclose(q, expected, atol=1e-9)


def test_hold_gain_above_the_maximum_is_refused() -> None:
    from setbased.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="hold_gain_per_s"):
        TaskStack(
            [InsideBall(np.zeros(3), 1.0, 0.0), Position(np.ones(3), 1.0)],
            3,
            dt_s=DT_S,
            hold_gain_per_s=2.0 / DT_S,
        )


def test_mode_search_is_lazy() -> None:
    """40 candidates (2^40 subsets): the paper order stops at the first admissible one."""
    tasks = [Interval(0, -1.0, 1.0, 1e-3)]
    tasks[0].name = "i0"
    many: list[SetBasedTask[FloatArray]] = []
    for k in range(40):
        t = Slab(np.array([0.0, 1.0, 0.0]), -1.0 - k, 1.0 + 1e-3 * k, 0.01)
        t.name = f"s{k}"
        many.append(t)
    stack = TaskStack([*many, Position(np.array([0.0, -5.0, 0.0]), 1.0)], 3, dt_s=DT_S)
    out = stack.step(np.array([0.0, 1.0, 0.0]))  # within the band of every upper bound
    assert out.modes_tried == 1  # the goal pulls inward: all free is admissible at once


def test_a_step_cannot_jump_across_an_obstacle() -> None:
    """At gain 1/dt one step would carry the point from 0.1 m outside a sphere to the far
    side (both samples outside it): the linear prediction refuses that step and freezes."""
    task = OutsideSphere(np.zeros(3), 0.5, 0.0)
    stack = TaskStack([task, Position(np.array([-1.45, 0.0, 0.05]), 1.0 / DT_S)], 3, dt_s=DT_S)
    q = np.array([0.6, 0.0, 0.0])
    step = stack.step(q)
    assert step.frozen == (True,)
    segment = [q + s * DT_S * step.q_dot for s in np.linspace(0.0, 1.0, 101)]
    assert min(task.value(p) for p in segment) >= 0.5 - 1e-9  # no tunnelling within the step
