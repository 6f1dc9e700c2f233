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

from setbased._validation import FloatArray
from setbased.core import TaskStack
from setbased.core.stack import StackStep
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


def _lockstep(
    make: Callable[[str], TaskStack[Any]],
    state0: Any,
    advance: Callable[[Any, FloatArray], Any],
    steps: int,
) -> int:
    """Run both backends side by side; return the number of steps with a frozen task."""
    compiled, reference = make("compiled"), make("numpy")
    assert compiled.backend == "compiled"
    assert reference.backend == "numpy"
    xc, xr = state0, state0
    frozen_steps = 0
    for _ in range(steps):
        oc, orf = compiled.step(xc), reference.step(xr)
        _same_decisions(oc, orf)
        frozen_steps += any(oc.frozen)
        xc, xr = advance(xc, oc.q_dot), advance(xr, orf.q_dot)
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


def test_unknown_backend_is_refused() -> None:
    from setbased.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="backend"):
        TaskStack(
            [Interval(0, -1.0, 1.0, 0.0), Position(np.zeros(3), 1.0)],
            3,
            backend="fortran",  # type: ignore[arg-type]
        )
