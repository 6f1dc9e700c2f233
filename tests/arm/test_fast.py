"""The numba fast path agrees with the reference TaskStack step for step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from setbased.arm import (
    ArmController,
    ArmState,
    CapsuleTask,
    ColumnTask,
    DHChain,
    FastArmStep,
    JointLimitTask,
    LinkPoint,
    PositionFovTask,
    SphereTask,
    numba_available,
)
from setbased.arm import controller as controller_module
from setbased.arm.fast import supports
from setbased.core import ModeOrder, TaskStack
from setbased.errors import InvalidParameterError
from setbased.scenarios import load_scenario
from setbased.sim.arm import ArmResult, simulate
from setbased.sim.arm_build import build_controller

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")


@pytest.mark.parametrize("name", ["ur5-column", "ur5-multi"])
def test_fast_simulation_matches_reference(name: str, column_run: ArmResult) -> None:
    scenario = load_scenario(name)
    if name == "ur5-multi":
        scenario = scenario.model_copy(update={"duration_s": 8.0})
        reference = simulate(scenario, backend="reference")
    else:
        reference = column_run
    fast = simulate(scenario, backend="fast")
    assert fast.backend == "fast"
    assert reference.backend == "reference"
    np.testing.assert_array_equal(fast.mode, reference.mode)
    np.testing.assert_array_equal(fast.frozen, reference.frozen)
    np.testing.assert_allclose(fast.q, reference.q, atol=1e-9)
    np.testing.assert_allclose(fast.q_dot, reference.q_dot, atol=1e-9)
    np.testing.assert_allclose(fast.set_values, reference.set_values, atol=1e-9)
    np.testing.assert_allclose(fast.set_rates, reference.set_rates, atol=1e-9)
    np.testing.assert_allclose(fast.equality_error, reference.equality_error, atol=1e-9)


@pytest.mark.parametrize("dt_s", [0.0, 1.0 / 125.0])
def test_fast_step_matches_reference_at_random_states(
    robot: DHChain, rng: np.random.Generator, dt_s: float
) -> None:
    """Random configurations and obstacles placed right at the boundary so that several
    set-based tasks are candidates and multi-task modes (and the fallback) occur. Five set
    tasks on six joints: even the all-frozen mode leaves a non-zero q_dot, so no mode decision
    rests on the sign of a rounding error. With the one-step prediction (dt_s > 0), gains up
    to 20/s and gaps up to 3 cm outside the band make tasks join the candidates late (frozen
    although not within the band at the start of the step) and the search repeat."""
    seen_modes: set[int] = set()
    late = 0
    for _ in range(80):
        q = rng.uniform(-math.pi, math.pi, 6)
        state = ArmState.compute(robot, q)
        tasks = []
        far = 0.03 if dt_s > 0.0 else 0.004
        for j, link in enumerate((6, 3)):
            p = state.point_position(LinkPoint(link))
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            dist = 0.1 + rng.uniform(-0.002, far)
            point = LinkPoint(link)
            tasks.append(SphereTask(p + dist * direction, radius_m=0.1, point=point, name=f"s{j}"))
        gap = 0.1 + rng.uniform(-0.002, far, 2)
        tasks.append(
            ColumnTask(state.ee_position + np.array([gap[0], 0, 0]), [0, 0, 1], radius_m=0.1)
        )
        tasks.append(
            CapsuleTask(
                state.ee_position + np.array([0, gap[1], 0]), [1, 0, 0], length_m=0.1, radius_m=0.1
            )
        )
        tasks.append(JointLimitTask(1, lower_rad=q[1] - 0.001, upper_rad=q[1] + 1.0))
        gain = rng.uniform(0.4, 20.0) if dt_s > 0.0 else 0.4
        eq = PositionFovTask(rng.uniform(-0.5, 0.5, 3), rng.normal(size=3), gain=gain)
        stack = TaskStack([*tasks, eq], 6, damping=0.01, band=0.005, dt_s=dt_s)
        ref = stack.step(state)
        fast = FastArmStep(robot, stack)
        fast.step_inplace(q)
        assert fast.mode == ref.mode
        assert fast.fallback == ref.fallback
        assert fast.modes_tried == ref.modes_tried
        np.testing.assert_allclose(fast.q_dot, ref.q_dot, atol=1e-9, rtol=1e-9)
        np.testing.assert_allclose(fast.values, [s.value for s in ref.set_tasks], atol=1e-12)
        np.testing.assert_allclose(fast.rates, [s.rate for s in ref.set_tasks], atol=1e-9)
        seen_modes.add(ref.mode)
        late += any(s.frozen and s.lower + 0.005 < s.value < s.upper - 0.005 for s in ref.set_tasks)
    assert len(seen_modes) > 5  # several multi-task modes were exercised
    if dt_s > 0.0:
        assert late >= 3  # late candidates (frozen outside the band) were exercised


def test_fast_path_reads_the_prediction_period(robot: DHChain) -> None:
    """A column 12 mm away approached at 10/s: the band test alone leaves it free, the
    one-step prediction freezes it; the kernel follows the stack's dt_s."""
    q = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    ee = ArmState.compute(robot, q).ee_position
    column = ColumnTask(ee + np.array([0.0, 0.112, 0.0]), [0, 0, 1], radius_m=0.1)
    eq = PositionFovTask([0.55, 0.40, 0.30], [1, 0, 0], gain=10.0)
    modes = []
    for dt_s in (None, 1.0 / 125.0):
        stack = TaskStack([column, eq], 6, damping=0.01, band=0.005, dt_s=dt_s)
        fast = FastArmStep(robot, stack)
        fast.step_inplace(q)
        ref = stack.step(ArmState.compute(robot, q))
        assert (fast.mode, fast.modes_tried) == (ref.mode, ref.modes_tried)
        modes.append(fast.mode)
    assert modes == [1, 2]


def test_unsupported_stacks_are_refused(robot: DHChain) -> None:
    eq = PositionFovTask([0.5, 0.0, 0.3], [1, 0, 0], gain=0.4)
    col = ColumnTask([0.5, 0, 0], [0, 0, 1], radius_m=0.1)
    assert supports(TaskStack([col, eq], 6)) is None
    assert supports(TaskStack([eq, col], 6)) is not None  # low-priority set task
    assert supports(TaskStack([col, eq], 6, mode_order=ModeOrder.MIN_NORM)) is not None
    with pytest.raises(InvalidParameterError):
        FastArmStep(robot, TaskStack([eq, col], 6))
    with pytest.raises(InvalidParameterError, match="backend"):
        ArmController(robot, [eq, col], backend="fast")


def test_auto_backend_falls_back_without_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    scenario = load_scenario("ur5-column")
    assert build_controller(scenario, backend="auto").backend == "fast"
    monkeypatch.setattr(controller_module, "numba_available", lambda: False)
    assert build_controller(scenario, backend="auto").backend == "reference"


def test_scenario_backend_field_selects_the_kernel() -> None:
    base = load_scenario("ur5-column")
    controller = base.controller.model_copy(update={"backend": "auto"})
    scenario = base.model_copy(update={"duration_s": 2.0, "controller": controller})
    fast = simulate(scenario)
    assert fast.backend == "fast"
    reference = simulate(scenario, backend="reference")
    assert reference.backend == "reference"
    np.testing.assert_allclose(fast.q, reference.q, atol=1e-9)
    np.testing.assert_array_equal(fast.mode, reference.mode)


def test_fast_controller_rejects_bad_joint_angles() -> None:
    controller = build_controller(load_scenario("ur5-column"), backend="fast")
    for bad in ([0.0, float("nan"), 0, 0, 0, 0], [0.0] * 5, ["a"] * 6):
        with pytest.raises(InvalidParameterError, match=r"^q:"):
            controller.compute(bad)


def test_fast_controller_step_matches_the_reference_controller_over_a_run() -> None:
    """ArmController.step on the fast backend (the record, the command and the FastArmStep
    attributes of the last step) against the reference backend, from the same states over
    the whole ur5-column run: identical decisions, q_dot within 1e-9."""
    from setbased.contract import ArmCommand, ArmObservation

    scenario = load_scenario("ur5-column")
    fast = build_controller(scenario, backend="fast")
    reference = build_controller(scenario, backend="reference")
    assert fast.backend == "fast"
    assert reference.backend == "reference"
    kernel = fast._fast
    assert kernel is not None
    q = np.array(scenario.robot.start_q_rad, dtype=np.float64)
    frozen_steps = 0
    for k in range(round(scenario.duration_s / scenario.dt_s)):
        observation = ArmObservation(t_s=k * scenario.dt_s, q_rad=q)
        command, out = fast.step(observation)
        ref_command, ref = reference.step(observation)
        assert type(command) is ArmCommand
        assert command == ArmCommand(q_dot_radps=out.q_dot)
        assert command.q_dot_radps is out.q_dot
        assert (out.mode, out.fallback, out.backtracks, out.modes_tried) == (
            ref.mode,
            ref.fallback,
            ref.backtracks,
            ref.modes_tried,
        )
        np.testing.assert_array_equal(out.frozen, ref.frozen)
        np.testing.assert_allclose(out.q_dot, ref_command.q_dot_radps, atol=1e-9)
        np.testing.assert_allclose(out.scale, ref.scale, atol=1e-12)
        np.testing.assert_allclose(out.set_values, ref.set_values, atol=1e-9)
        np.testing.assert_allclose(out.set_rates, ref.set_rates, atol=1e-9)
        np.testing.assert_allclose(out.equality_error, ref.equality_error, atol=1e-9)
        # the kernel object's view of the same step
        np.testing.assert_array_equal(kernel.q_dot, out.q_dot)
        np.testing.assert_array_equal(kernel.values, out.set_values)
        np.testing.assert_array_equal(kernel.rates, out.set_rates)
        np.testing.assert_array_equal(kernel.error, out.equality_error)
        assert (kernel.mode, kernel.scale, kernel.backtracks) == (
            out.mode,
            out.scale,
            out.backtracks,
        )
        frozen_steps += bool(out.frozen.any())
        q = q + scenario.dt_s * ref.q_dot
    assert frozen_steps >= 50


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_fast_controller_copied_mid_run_continues_bit_for_bit(how):
    """Reported by an adversarial review: ``copy.deepcopy`` of the default (fast) controller
    raised ``TypeError: cannot pickle 'module' object``."""
    import copy
    import pickle

    from setbased.contract import ArmObservation
    from setbased.scenarios.arm import ArmScenario
    from setbased.scenarios.base import read_scenario
    from setbased.sim.arm_build import build_controller

    scenario = read_scenario("ur5-column", ArmScenario)
    controller = build_controller(scenario)
    assert controller.backend == "fast"
    q = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    dt = scenario.dt_s

    def run(c, q, steps):
        out = []
        for k in range(steps):
            command, _ = c.step(ArmObservation(t_s=k * dt, q_rad=q))
            q = q + dt * command.q_dot_radps
            out.append(q)
        return q, np.array(out)

    q, _ = run(controller, q, 200)
    twin = (
        copy.deepcopy(controller) if how == "deepcopy" else pickle.loads(pickle.dumps(controller))
    )
    _, a = run(controller, q, 300)
    _, b = run(twin, q, 300)
    assert np.array_equal(a, b)
