import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.core import (
    ModeOrder,
    TaskStack,
    damped_pinv,
    in_tangent_cone,
    nullspace_projector,
)
from setbased.errors import InvalidParameterError
from tests.core.toy import Coordinate, LinearPosition, SphereDistance

I3 = np.eye(3)


def test_no_set_task_near_a_bound_uses_mode_1():
    goal = np.array([1.0, 0.0, 0.0])
    stack = TaskStack(
        [SphereDistance("s", I3, np.array([0.0, 5.0, 0.0]), 1.0), LinearPosition(I3, goal)],
        3,
        damping=0.0,
    )
    step = stack.step(np.zeros(3))
    assert step.mode == 1
    assert step.frozen == (False,)
    assert step.modes_tried == 1
    assert not step.fallback
    np.testing.assert_allclose(step.q_dot, goal)


def test_single_set_task_reduces_to_algorithm_2():
    # Start on the sphere's boundary with the goal straight through it.
    centre = np.array([1.0, 0.0, 0.0])
    goal = np.array([2.0, 0.1, 0.0])
    for start in (np.array([0.5, 0.0, 0.0]), np.array([0.5, 0.0, 0.3]), np.array([-3.0, 0, 0])):
        sphere = SphereDistance("s", I3, centre, 0.5)
        pos = LinearPosition(I3, goal, gain=0.4)
        stack = TaskStack([sphere, pos], 3, damping=1e-2, band=0.0, hold="paper")
        step = stack.step(start)
        # Algorithm 2 by hand: eq. (3), tangent cone, else eq. (4).
        J1 = pos.jacobian(start)
        q1 = damped_pinv(J1, 1e-2) @ (pos.gain @ pos.error(start))
        Ja = sphere.jacobian(start).reshape(1, -1)
        sigma = sphere.value(start)
        if in_tangent_cone(sigma, float((Ja @ q1)[0]), 0.5, math.inf):
            expected, mode = q1, 1
        else:
            expected, mode = nullspace_projector(Ja) @ q1, 2
        assert step.mode == mode
        np.testing.assert_allclose(step.q_dot, expected, atol=1e-12)
    # the first start is on the boundary heading in: mode 2 with zero distance rate
    step = TaskStack(
        [SphereDistance("s", I3, centre, 0.5), LinearPosition(I3, goal)], 3, hold="paper"
    ).step(np.array([0.5, 0.0, 0.0]))
    assert step.mode == 2
    assert abs(step.set_tasks[0].rate) < 1e-12


def _limits(n_tasks: int) -> list[Coordinate]:
    return [Coordinate(f"q{i}", i, 3, 0.0, math.inf) for i in range(n_tasks)]


def test_two_frozen():
    # All three coordinates at their lower limit; the goal pushes q0 and q1 out, q2 in.
    stack = TaskStack([*_limits(3), LinearPosition(I3, np.array([-1.0, -1.0, 1.0]))], 3)
    step = stack.step(np.zeros(3))
    assert step.frozen == (True, True, False)
    assert step.mode == 1 + 1 + 2
    assert not step.fallback
    # HoldRule.TRACK: each frozen task moves to its band edge (1e-3) at the hold gain (10/s),
    # through the damped pseudo-inverse (mu = 1e-2): 1e-2 / (1 + 1e-4).
    np.testing.assert_allclose(step.q_dot[:2], 1e-2 / (1.0 + 1e-4), atol=1e-12)
    paper = TaskStack(
        [*_limits(3), LinearPosition(I3, np.array([-1.0, -1.0, 1.0]))], 3, hold="paper"
    ).step(np.zeros(3))
    assert paper.frozen == (True, True, False)
    np.testing.assert_allclose(paper.q_dot[:2], 0.0, atol=1e-12)
    assert step.q_dot[2] > 0.0
    # fewest frozen first: {}, {0}, {1}, {2}, then {0, 1} passes
    assert step.modes_tried == 5


def test_fallback_all_frozen():
    stack = TaskStack(
        [*_limits(3), LinearPosition(I3, np.array([-1.0, -1.0, -1.0]))], 3, hold="paper"
    )
    step = stack.step(np.zeros(3))
    assert step.frozen == (True, True, True)
    assert step.fallback
    assert step.mode == 8
    np.testing.assert_allclose(step.q_dot, 0.0, atol=1e-12)


def test_interior_tasks_are_pruned():
    far = [SphereDistance(f"far{i}", I3, np.array([10.0 + i, 10.0, 0.0]), 1.0) for i in range(20)]
    near = SphereDistance("near", I3, np.array([1.0, 0.0, 0.0]), 0.5)
    stack = TaskStack([*far, near, LinearPosition(I3, np.array([2.0, 0.0, 0.0]))], 3)
    step = stack.step(np.array([0.5, 0.0, 0.0]))
    assert step.modes_tried == 2  # only 'near' is a candidate: 2 modes, not 2^21
    assert step.frozen[-1]
    assert not any(step.frozen[:-1])


def test_min_norm_policy_picks_the_smaller_velocity():
    # q0 at its limit; goal pushes q0 out and q1 in. Paper order freezes q0 (mode 2).
    # With min-norm the mode freezing both q0 and q1 has a smaller |q_dot| and is admissible.
    tasks = [Coordinate("q0", 0, 3, 0.0, math.inf), Coordinate("q1", 1, 3, 0.0, math.inf)]
    goal = LinearPosition(I3, np.array([-1.0, 1.0, 1.0]))
    paper = TaskStack([*tasks, goal], 3, mode_order=ModeOrder.PAPER).step(np.zeros(3))
    small = TaskStack([*tasks, goal], 3, mode_order="min-norm").step(np.zeros(3))
    assert paper.frozen == (True, False)
    assert small.frozen == (True, True)
    assert np.linalg.norm(small.q_dot) < np.linalg.norm(paper.q_dot)


def test_low_priority_set_task_blocks_tasks_below_it():
    # eq1: q0 + q1 held; set task b (low priority): q1 >= 0; eq2 pushes q1 negative.
    sum_task = LinearPosition(np.array([[1.0, 1.0, 0.0]]), np.array([0.0]))
    sum_task.name = "sum"
    push = LinearPosition(np.array([[0.0, 1.0, 0.0]]), np.array([-1.0]))
    push.name = "push"
    stack = TaskStack([sum_task, Coordinate("b", 1, 3, 0.0, math.inf), push], 3, hold="paper")
    assert stack.high_priority == (False,)
    step = stack.step(np.zeros(3))
    assert step.frozen == (True,)
    assert abs(step.set_tasks[0].rate) < 1e-12


def test_fast_approach_freezes_before_the_band():
    # 0.05 m outside the band, closing at about 10 m/s: one 8 ms step would overshoot R_s.
    sphere = SphereDistance("s", I3, np.array([1.0, 0.0, 0.0]), 0.5)
    goal = LinearPosition(I3, np.array([2.0, 0.0, 0.01]), gain=7.0)
    start = np.array([0.45, 0.0, 0.0])  # sigma = 0.55
    plain = TaskStack([sphere, goal], 3, band=0.001).step(start)
    predicted = TaskStack([sphere, goal], 3, band=0.001, dt_s=0.008).step(start)
    assert plain.frozen == (False,)
    assert predicted.frozen == (True,)
    assert predicted.modes_tried == 2  # mode 1, then the late candidate's mode 2
    # HoldRule.TRACK: the frozen task closes on its band edge 0.501 at 10/s, not faster; the
    # state is the velocity's own vector, so the prediction is exact and no drift remains.
    assert predicted.set_tasks[0].rate == pytest.approx(10.0 * (0.501 - 0.55), rel=1e-3)


def test_frozen_task_is_held_until_its_free_rate_points_away():
    # q0 >= 0 with a 0.01 band. Frozen at 0.005, then moved to 0.02 (outside the band) while
    # the goal still pulls q0 down: a memoryless band test would release it; the stack holds
    # it (Algorithm 2 leaves mode 2 only when the free rate points into the set).
    limit = Coordinate("q0", 0, 3, 0.0, math.inf)
    pull = LinearPosition(I3, np.array([-1.0, 0.0, 0.0]))
    stack = TaskStack([limit, pull], 3, band=0.01)
    assert stack.step(np.array([0.005, 0.0, 0.0])).frozen == (True,)
    held = stack.step(np.array([0.02, 0.0, 0.0]))
    assert held.frozen == (True,)
    stack.reset()
    assert stack.step(np.array([0.02, 0.0, 0.0])).frozen == (False,)
    # once the goal moves to the free side the held task is released
    assert stack.step(np.array([0.005, 0.0, 0.0])).frozen == (True,)
    pull.desired = np.array([1.0, 0.0, 0.0])
    assert stack.step(np.array([0.005, 0.0, 0.0])).frozen == (False,)


def test_band_must_fit_inside_the_set():
    with pytest.raises(InvalidParameterError, match="wider than twice"):
        TaskStack(
            [Coordinate("narrow", 0, 3, 0.0, 0.004), LinearPosition(I3, np.zeros(3))],
            3,
            band=0.005,
        )


def test_stack_validation():
    with pytest.raises(InvalidParameterError, match="levels"):
        TaskStack([], 3)
    with pytest.raises(InvalidParameterError, match="unique"):
        TaskStack([*_limits(1), *_limits(1)], 3)
    with pytest.raises(InvalidParameterError, match="damping"):
        TaskStack(_limits(1), 3, damping=float("nan"))
    with pytest.raises(InvalidParameterError, match="upper"):
        Coordinate("bad", 0, 3, 1.0, 0.0)
    with pytest.raises(InvalidParameterError, match="gain"):
        LinearPosition(I3, np.zeros(3), gain=-1.0)
    with pytest.raises(InvalidParameterError, match="desired"):
        LinearPosition(I3, np.array([np.nan, 0.0, 0.0]))


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 6),
    seed=st.integers(0, 2**31 - 1),
    n_spheres=st.integers(1, 3),
)
def test_high_priority_set_task_that_starts_valid_stays_valid(n, seed, n_spheres):
    """Property: high-priority sphere tasks never leave [R, inf) (tolerance 1e-9).

    A 'linear arm' p = A q integrates q += dt q_dot with the controller's q_dot; obstacles,
    goal and start are random, the start outside every sphere.
    """
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(3, n))
    A /= np.linalg.norm(A, 2)
    q = rng.normal(size=n)
    p0 = A @ q
    spheres = []
    for i in range(n_spheres):
        centre = p0 + rng.uniform(-1.0, 1.0, size=3)
        radius = rng.uniform(0.05, 0.95) * float(np.linalg.norm(p0 - centre))
        spheres.append(SphereDistance(f"s{i}", A, centre, radius))
    goal = p0 + rng.uniform(-2.0, 2.0, size=3)
    stack = TaskStack([*spheres, LinearPosition(A, goal, gain=1.0)], n, band=0.02)
    dt = 0.005
    worst = math.inf
    for _ in range(400):
        step = stack.step(q)
        q = q + dt * step.q_dot
        worst = min(worst, *(s.value(q) - s.lower for s in spheres))
    assert worst >= -1e-9


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), gain=st.floats(1.0, 60.0))
def test_prediction_keeps_the_set_at_any_speed(seed, gain):
    """Property: with the one-step prediction a tiny band (1e-4) suffices at high gains."""
    rng = np.random.default_rng(seed)
    n = 4
    A = rng.normal(size=(3, n))
    A /= np.linalg.norm(A, 2)
    q = rng.normal(size=n)
    p0 = A @ q
    goal = p0 + rng.uniform(1.0, 2.0) * rng.normal(size=3) / 2.0
    centre = 0.5 * (p0 + goal) + rng.uniform(-0.05, 0.05, size=3)
    radius = 0.8 * float(np.linalg.norm(p0 - centre))
    sphere = SphereDistance("s", A, centre, radius)
    dt = 0.008
    stack = TaskStack([sphere, LinearPosition(A, goal, gain=gain)], n, band=1e-4, dt_s=dt)
    worst = math.inf
    for _ in range(300):
        q = q + dt * stack.step(q).q_dot
        worst = min(worst, sphere.value(q) - radius)
    assert worst >= -1e-9


def test_min_norm_fallback_means_no_smaller_mode_was_admissible():
    """MIN_NORM picks the smallest |q_dot| among admissible modes (here: both frozen) but
    reports fallback only when no mode with fewer frozen tasks was admissible."""
    tasks = [Coordinate("q0", 0, 3, 0.0, math.inf), Coordinate("q1", 1, 3, 0.0, math.inf)]
    goal = LinearPosition(I3, np.array([-1.0, 1.0, 1.0]))
    small = TaskStack([*tasks, goal], 3, mode_order="min-norm", hold="paper").step(np.zeros(3))
    assert small.frozen == (True, True)
    assert not small.fallback  # freezing q0 alone was admissible
    both_out = LinearPosition(I3, np.array([-1.0, -1.0, 1.0]))
    forced = TaskStack([*tasks, both_out], 3, mode_order="min-norm").step(np.zeros(3))
    assert forced.frozen == (True, True)
    assert forced.fallback  # every smaller mode failed the tangent cone
