"""The compiled TaskStack path (numba, the default) against the numpy reference over whole runs.

Both backends run the same closed loop ``q+ = q + dt q_dot`` side by side; at every step
q_dot agrees to 1e-12 (rtol and atol) and the mode decisions (frozen flags, mode, modes
tried, fallback, scale, step-guard halvings) are identical. Each run must reach a frozen mode
on enough steps, so the null-space recursion of eq. (4) is compared, not only eq. (3).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased._validation import FloatArray
from setbased.core import TaskStack
from setbased.core.stack import StackStep
from setbased.errors import InvalidParameterError
from tests.core.test_guarantee import DT_S, InsideBall, Interval, OutsideSphere, Position, Slab
from tests.core.toy import Coordinate, LinearPosition, SphereDistance

TOL = 1e-12


def _same_decisions(a: StackStep, b: StackStep) -> None:
    assert a.frozen == b.frozen
    assert a.mode == b.mode
    assert a.modes_tried == b.modes_tried
    assert a.fallback == b.fallback
    assert a.backtracks == b.backtracks
    np.testing.assert_allclose(a.scale, b.scale, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(a.q_dot, b.q_dot, rtol=TOL, atol=TOL)
    # the record: every set task's status and every equality error
    assert len(a.set_tasks) == len(b.set_tasks)
    for sa, sb in zip(a.set_tasks, b.set_tasks):
        assert (sa.name, sa.lower, sa.upper, sa.frozen) == (sb.name, sb.lower, sb.upper, sb.frozen)
        # the two loops' states drift apart by rounding over a run
        np.testing.assert_allclose(sa.value, sb.value, rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(sa.rate, sb.rate, rtol=1e-9, atol=1e-11)
    assert len(a.equality_errors) == len(b.equality_errors)
    for ea, eb in zip(a.equality_errors, b.equality_errors):
        np.testing.assert_allclose(ea, eb, rtol=1e-9, atol=1e-11)


def _lockstep(
    make: Callable[[str], TaskStack[Any]],
    state0: Any,
    advance: Callable[[Any, FloatArray], Any],
    steps: int,
    *,
    shared: bool = False,
) -> int:
    """Run both backends side by side; return the number of steps with a frozen task.
    ``shared``: both step from the reference's state (the per-step agreement, without the
    rounding drift of two separate loops)."""
    compiled, reference = make("compiled"), make("numpy")
    assert compiled.backend == "compiled"
    assert reference.backend == "numpy"
    xc, xr = state0, state0
    frozen_steps = 0
    for _ in range(steps):
        oc, orf = compiled.step(xc), reference.step(xr)
        _same_decisions(oc, orf)
        frozen_steps += any(oc.frozen)
        xr = advance(xr, orf.q_dot)
        xc = xr if shared else advance(xc, oc.q_dot)
    return frozen_steps


def _point(q: FloatArray, q_dot: FloatArray) -> FloatArray:
    return q + DT_S * q_dot


CASES: list[tuple[str, Callable[[], list[Any]], FloatArray, dict[str, Any]]] = [
    (
        "ball",
        lambda: [InsideBall(np.zeros(3), 1.0, 1e-3), Position(np.array([0.0, 3.0, 0.2]), 20.0)],
        np.array([0.0, 0.5, 0.0]),
        {},
    ),
    (
        "sphere-paper-undamped",
        lambda: [
            OutsideSphere(np.zeros(3), 0.5, 1e-3),
            Position(np.array([-1.45, 0.0, 0.05]), 5.0),
        ],
        np.array([1.5, 0.02, 0.0]),
        {"hold": "paper", "damping": 0.0},
    ),
    (
        "slab-limits",
        lambda: [
            Slab(np.array([0.6, 0.8, 0.0]), -0.3, 0.3, 1e-3),
            Position(np.array([2.0, 2.0, 1.0]), 10.0),
        ],
        np.zeros(3),
        {"velocity_limits": 0.5, "damping": 1e-1},
    ),
    (
        "interval-min-norm",
        lambda: [
            Interval(0, -0.4, 0.4, 1e-3),
            Position(np.array([1.0, -1.0, 0.5]), 8.0),
        ],
        np.zeros(3),
        {"mode_order": "min-norm"},
    ),
    (
        "many-set-tasks",
        lambda: [
            Coordinate("x", 0, 3, -0.3, 0.3),
            Coordinate("y", 1, 3, -0.25, 0.25),
            SphereDistance("s", np.eye(3), np.array([0.2, 0.0, 0.3]), 0.15),
            LinearPosition(np.eye(3), np.array([1.0, 1.0, 1.0]), gain=5.0),
            Coordinate("z", 2, 3, -math.inf, 0.6),
        ],
        np.array([0.0, 0.0, -0.2]),
        {"velocity_limits": [1.0, 1.0, 2.0]},
    ),
    (
        "linear-prediction",
        lambda: [
            OutsideSphere(np.zeros(3), 0.5, 1e-3),
            Position(np.array([-1.45, 0.1, 0.05]), 5.0),
        ],
        np.array([1.5, 0.0, 0.02]),
        {"predict": "linear"},
    ),
]


@pytest.mark.parametrize(("name", "levels", "q0", "options"), CASES, ids=[c[0] for c in CASES])
def test_point_robot_stacks_match_the_reference(
    name: str, levels: Callable[[], list[Any]], q0: FloatArray, options: dict[str, Any]
) -> None:
    tasks = levels()

    def make(backend: str) -> TaskStack[FloatArray]:
        return TaskStack(tasks, 3, dt_s=DT_S, backend=backend, **options)  # type: ignore[arg-type]

    frozen = _lockstep(make, q0, _point, 300)
    assert frozen >= 10, f"{name}: only {frozen} steps reached a frozen mode"


def test_ur5_column_stack_matches_the_reference_over_a_whole_run() -> None:
    from setbased.arm.fast import ArmPredictor
    from setbased.arm.kinematics import ArmState
    from setbased.scenarios.arm import ArmScenario
    from setbased.scenarios.base import read_scenario
    from setbased.sim.arm import build
    from setbased.sim.arm_build import build_controller

    scenario = read_scenario("ur5-column", ArmScenario)
    assembly = build(scenario)
    chain = build_controller(scenario, backend="reference").chain
    levels = build_controller(scenario, backend="reference").stack.levels
    predictor = ArmPredictor(chain)

    def make(backend: str) -> TaskStack[ArmState]:
        return TaskStack(
            levels,
            chain.n,
            damping=scenario.solver.damping,
            band=scenario.solver.band_m,
            dt_s=scenario.dt_s,
            velocity_limits=np.full(chain.n, np.pi),
            predict=predictor,
            backend=backend,  # type: ignore[arg-type]
        )

    def advance(state: ArmState, q_dot: FloatArray) -> ArmState:
        return ArmState.compute(chain, state.q + scenario.dt_s * q_dot)

    state0 = ArmState.compute(chain, np.asarray(assembly.state0.q_rad))  # type: ignore[attr-defined]
    frozen = _lockstep(make, state0, advance, assembly.steps)
    assert frozen >= 50, f"the column froze on only {frozen} steps"


def _ur5_levels() -> tuple[Any, Any, list[Any]]:
    from setbased.bench.core import eight_task_levels
    from setbased.scenarios.arm import ArmScenario
    from setbased.scenarios.base import read_scenario
    from setbased.sim.arm_build import build_controller

    scenario = read_scenario("ur5-column", ArmScenario)
    controller = build_controller(scenario, backend="reference")
    return scenario, controller.chain, eight_task_levels(controller.stack.levels)


def _ur5_settings(scenario: Any, chain: Any, predictor: Any) -> dict[str, Any]:
    """The ur5-column solver options of ``setbased bench core``."""
    return {
        "damping": scenario.solver.damping,
        "band": scenario.solver.band_m,
        "dt_s": scenario.dt_s,
        "velocity_limits": np.full(chain.n, np.pi),
        "predict": predictor,
    }


UR5_OPTIONS: list[dict[str, Any]] = [
    {},
    {"hold": "paper"},
    {"mode_order": "min-norm"},
    {"predict": "linear"},
    {"velocity_limits": None, "damping": 0.05},
]


@pytest.mark.parametrize("options", UR5_OPTIONS, ids=lambda o: ",".join(o) or "default")
def test_eight_task_ur5_stack_matches_the_reference_over_a_whole_run(
    options: dict[str, Any],
) -> None:
    """The 8-task stack of ``setbased bench core`` (column at the end effector and at the
    wrist, five joint limits, position + field of view) over 2000 steps of its closed loop,
    both backends stepping from the same states with their own memory; the joint limits and
    the column bind on part of the run."""
    from setbased.arm.fast import ArmPredictor
    from setbased.arm.kinematics import ArmState

    scenario, chain, levels = _ur5_levels()
    predictor = ArmPredictor(chain)
    settings = {**_ur5_settings(scenario, chain, predictor), **options}

    def make(backend: str) -> TaskStack[ArmState]:
        return TaskStack(levels, chain.n, backend=backend, **settings)  # type: ignore[arg-type]

    def advance(state: ArmState, q_dot: FloatArray) -> ArmState:
        return ArmState.compute(chain, state.q + scenario.dt_s * q_dot)

    q0 = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    frozen = _lockstep(make, ArmState.compute(chain, q0), advance, 2000, shared=True)
    assert frozen >= 100, f"only {frozen} steps reached a frozen mode"


def test_compiled_state_follows_reset_bounds_and_options() -> None:
    """reset() clears the held flags, an assigned bound or stack option is read at the next
    step: the compiled stack keeps matching the reference through all three."""
    tasks: list[Any] = [
        Coordinate("x", 0, 3, -0.3, 0.3),
        Coordinate("y", 1, 3, -0.25, 0.25),
        LinearPosition(np.eye(3), np.array([1.0, 1.0, 1.0]), gain=5.0),
    ]
    compiled: TaskStack[FloatArray] = TaskStack(tasks, 3, dt_s=DT_S, backend="compiled")
    reference: TaskStack[FloatArray] = TaskStack(tasks, 3, dt_s=DT_S, backend="numpy")
    xc = xr = np.zeros(3)
    frozen_steps = 0
    for k in range(240):
        if k == 80:
            tasks[0].upper = 0.2
        if k == 120:
            compiled.reset()
            reference.reset()
        if k == 160:
            compiled.damping = reference.damping = 0.2
        oc, orf = compiled.step(xc), reference.step(xr)
        _same_decisions(oc, orf)
        frozen_steps += any(oc.frozen)
        xc, xr = _point(xc, oc.q_dot), _point(xr, orf.q_dot)
    assert frozen_steps >= 50
    assert max(s.value for s in compiled.step(xc).set_tasks[:1]) <= 0.2 + 1e-9


def test_a_wrong_jacobian_shape_is_reported_naming_the_field() -> None:
    class Scalar(Coordinate):
        def jacobian(self, state: FloatArray) -> FloatArray:
            return np.zeros(1)

    tasks: list[Any] = [Scalar("x", 0, 3, -1.0, 1.0), LinearPosition(np.eye(3), np.ones(3))]
    stack: TaskStack[FloatArray] = TaskStack(tasks, 3)
    with pytest.raises(InvalidParameterError, match="jacobian"):
        stack.step(np.zeros(3))


def test_stack_step_record_is_immutable_and_built_lazily() -> None:
    from dataclasses import FrozenInstanceError

    from setbased.core import SetTaskStatus

    tasks: list[Any] = [Coordinate("x", 0, 3, -0.3, 0.3), LinearPosition(np.eye(3), np.ones(3))]
    stack: TaskStack[FloatArray] = TaskStack(tasks, 3, dt_s=DT_S)
    out = stack.step(np.array([0.1, 0.0, 0.0]))
    with pytest.raises(FrozenInstanceError):
        out.mode = 3  # type: ignore[misc]
    status = out.set_tasks[0]
    assert status == SetTaskStatus("x", 0.1, float(out.q_dot[0]), -0.3, 0.3, False)
    assert out.set_tasks is out.set_tasks  # built once
    made = StackStep(out.q_dot, (False,), 1, False, 1, (status,), (np.zeros(3),))
    assert made.set_tasks == (status,)
    assert made.scale == 1.0
    assert made.backtracks == 0
    assert "mode=1" in repr(made)


def test_more_set_tasks_than_the_masks_hold_take_the_python_search() -> None:
    tasks: list[Any] = [Coordinate(f"c{i}", i % 3, 3, -1.0 - i, 1.0 + i) for i in range(63)]
    tasks.append(LinearPosition(np.eye(3), np.full(3, 5.0), gain=5.0))

    def make(backend: str) -> TaskStack[FloatArray]:
        return TaskStack(tasks, 3, dt_s=DT_S, backend=backend)  # type: ignore[arg-type]

    frozen = _lockstep(make, np.zeros(3), _point, 60)
    assert frozen >= 1


def test_unknown_backend_is_refused() -> None:
    from setbased.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="backend"):
        TaskStack(
            [Interval(0, -1.0, 1.0, 0.0), Position(np.zeros(3), 1.0)],
            3,
            backend="fortran",  # type: ignore[arg-type]
        )


def test_a_pickled_stack_rebuilds_its_workspace() -> None:
    import pickle

    tasks: list[Any] = [Coordinate("x", 0, 3, -0.3, 0.3), LinearPosition(np.eye(3), np.ones(3))]
    stack: TaskStack[FloatArray] = TaskStack(tasks, 3, dt_s=DT_S)
    x = np.zeros(3)
    for _ in range(30):
        x = _point(x, stack.step(x).q_dot)
    copy = pickle.loads(pickle.dumps(stack))
    reference: TaskStack[FloatArray] = pickle.loads(pickle.dumps(stack))
    reference.backend = "numpy"
    for _ in range(60):
        oc, orf = copy.step(x), reference.step(x)
        _same_decisions(oc, orf)
        x = _point(x, orf.q_dot)


def test_predictions_are_made_only_for_modes_that_need_them() -> None:
    """A mode that the tangent-cone and linear tests already reject costs no prediction: both
    backends call the predictor the same number of times at every step (the same lazy rule),
    and over the 8-task run some steps solve more modes than they predict."""
    from setbased.arm.fast import ArmPredictor
    from setbased.arm.kinematics import ArmState

    scenario, chain, levels = _ur5_levels()
    predictor = ArmPredictor(chain)
    calls = {"compiled": 0, "numpy": 0}

    def counted(backend: str) -> Callable[[ArmState, FloatArray, float], ArmState]:
        def predict(state: ArmState, q_dot: FloatArray, dt_s: float) -> ArmState:
            calls[backend] += 1
            return predictor(state, q_dot, dt_s)

        return predict

    stacks = {
        b: TaskStack(levels, chain.n, **_ur5_settings(scenario, chain, counted(b)), backend=b)  # type: ignore[arg-type]
        for b in ("compiled", "numpy")
    }
    q = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    saved = 0
    for _ in range(2000):
        state = ArmState.compute(chain, q)
        before = dict(calls)
        oc, orf = stacks["compiled"].step(state), stacks["numpy"].step(state)
        _same_decisions(oc, orf)
        made = {b: calls[b] - before[b] for b in calls}
        assert made["compiled"] == made["numpy"]
        assert 1 <= made["compiled"] <= oc.modes_tried + oc.backtracks + 8
        saved += made["compiled"] < oc.modes_tried
        q = q + scenario.dt_s * orf.q_dot
    assert saved >= 50, f"only {saved} steps skipped a prediction"


def test_set_jacobians_of_other_shapes_and_types_match_the_reference() -> None:
    """Set-based Jacobians given as (1, n) arrays or as lists: the compiled path copies the
    former and hands the latter to the reference path; both agree with the reference."""

    class Row(Coordinate):
        def jacobian(self, state: FloatArray) -> FloatArray:
            return super().jacobian(state).reshape(1, -1)

    class Listed(Coordinate):
        def jacobian(self, state: FloatArray) -> Any:
            return list(super().jacobian(state))

    for kind in (Row, Listed):

        def make(backend: str, kind: type[Coordinate] = kind) -> TaskStack[FloatArray]:
            tasks: list[Any] = [
                kind("x", 0, 3, -0.3, 0.3),
                Coordinate("y", 1, 3, -0.25, 0.25),
                LinearPosition(np.eye(3), np.array([1.0, 1.0, 1.0]), gain=5.0),
            ]
            return TaskStack(tasks, 3, dt_s=DT_S, backend=backend)  # type: ignore[arg-type]

        assert _lockstep(make, np.zeros(3), _point, 120) >= 20


@settings(max_examples=25, deadline=None)
@given(
    bounds=st.lists(
        st.tuples(st.integers(0, 2), st.floats(0.05, 0.5), st.floats(0.05, 0.5)),
        min_size=1,
        max_size=6,
    ),
    sphere=st.booleans(),
    goal_scale=st.floats(1.2, 3.0),
    options=st.fixed_dictionaries(
        {},
        optional={
            "hold": st.sampled_from(["paper", "track"]),
            "mode_order": st.sampled_from(["paper", "min-norm"]),
            "predict": st.just("linear"),
            "velocity_limits": st.floats(0.2, 2.0),
            "damping": st.sampled_from([0.0, 1e-3, 0.2]),
        },
    ),
    dt_s=st.sampled_from([0.01, 0.05, 0.2]),
)
def test_random_stacks_match_the_reference(bounds, sphere, goal_scale, options, dt_s):
    """Random stacks of joint intervals (and a sphere) under random options: both backends take
    the same decisions at every step. The goal lies beyond the first interval's upper bound,
    so every example reaches a frozen mode (checked)."""
    index, _, upper = bounds[0]
    goal = np.zeros(3)
    goal[index] = goal_scale * upper

    def make(backend: str) -> TaskStack[FloatArray]:
        tasks: list[Any] = [
            Coordinate(f"c{i}", j, 3, -lo, hi) for i, (j, lo, hi) in enumerate(bounds)
        ]
        if sphere:
            tasks.append(SphereDistance("s", np.eye(3), np.array([0.0, -0.6, 0.0]), 0.1))
        tasks.append(LinearPosition(np.eye(3), goal, gain=5.0))
        return TaskStack(tasks, 3, dt_s=dt_s, backend=backend, **options)  # type: ignore[arg-type]

    def advance(q: FloatArray, q_dot: FloatArray) -> FloatArray:
        return q + dt_s * q_dot

    # long enough to reach the bound at the velocity limit (found by hypothesis: 0.25 rad/s
    # at dt 0.01 s covered 0.3 of the 0.5 rad in 120 steps, and nothing froze)
    limit = options.get("velocity_limits", math.inf)
    steps = 120 if math.isinf(limit) else max(120, math.ceil(1.5 * upper / (limit * dt_s)))
    assert _lockstep(make, np.zeros(3), advance, steps, shared=True) >= 1
