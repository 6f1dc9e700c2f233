"""Fast and reference arm paths over whole runs (issue 7 item 3).

What is guaranteed and tested: fed the same joint angles step after step (the reference
run's q_des, so each controller keeps its own memory of frozen tasks), the numba kernel and
the reference TaskStack make the same decision at every step of whole runs (mode, frozen
flags, fallback) and the same velocity to 1e-9 rad/s: on random scenarios of the family, with
a goal moved by ``set_target`` and a feed-forward ``set_desired_rate`` every step, and near
singularities (unreachable goals, damping 1e-3, saturation). In closed loop the two runs are
not bit-identical: the step maps differ by rounding (1e-13), and the arm's redundancy (a 2-D
self-motion the tasks do not control) does not damp such differences, so trajectories can
separate by up to about 1e-3 rad over a long run (more where a run chatters between modes);
both stay safe, which is what the family benchmark checks on both backends.
"""

from __future__ import annotations

import numpy as np
import pytest

from setbased.arm import (
    ArmController,
    ArmState,
    ColumnTask,
    LinkPoint,
    PositionFovTask,
    SphereTask,
    ur5,
)
from setbased.arm.random_family import random_arm_scenario
from setbased.contract import ArmObservation
from setbased.sim.arm import compute_metrics, simulate
from setbased.sim.arm_build import build_controller

Q0 = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])


def _replay(fast: ArmController, ref: ArmController, qs: np.ndarray) -> int:
    """Feed both controllers the same joint angles; return the number of frozen steps."""
    assert fast.backend == "fast"
    assert ref.backend == "reference"
    frozen = 0
    for q in qs:
        a, b = fast.compute(q), ref.compute(q)
        assert a.mode == b.mode
        assert a.fallback == b.fallback
        np.testing.assert_array_equal(a.frozen, b.frozen)
        np.testing.assert_allclose(a.q_dot, b.q_dot, atol=1e-9, rtol=1e-9)
        np.testing.assert_allclose(a.set_values, b.set_values, atol=1e-12)
        np.testing.assert_allclose(a.equality_error, b.equality_error, atol=1e-12)
        assert a.scale == pytest.approx(b.scale, rel=1e-9, abs=1e-12)
        frozen += bool(np.any(a.frozen))
    return frozen


@pytest.mark.parametrize("seed", [0, 21])
def test_same_decisions_over_random_family_runs(seed: int) -> None:
    """Seed 21 is the family run whose closed loops separate (it chatters at a joint limit
    under saturation); step for step the backends still agree."""
    scenario, _ = random_arm_scenario(np.random.default_rng(seed))
    run = simulate(scenario, backend="reference")
    frozen = _replay(
        build_controller(scenario, backend="fast"),
        build_controller(scenario, backend="reference"),
        run.q_des[:500],
    )
    assert frozen > 20


def _controllers(
    goal: np.ndarray, *, damping: float, gain: float
) -> tuple[list[ArmController], list[PositionFovTask]]:
    robot = ur5("nominal")
    out, tasks = [], []
    for backend in ("fast", "reference"):
        column = ColumnTask([0.52, 0.0, 0.15], [0, 0, -1], radius_m=0.10, band_m=0.005)
        wrist = SphereTask([0.40, 0.0, 0.45], radius_m=0.08, point=LinkPoint(4))
        eq = PositionFovTask(goal, [1, 0, 0], gain=gain)
        out.append(
            ArmController(robot, [column, wrist, eq], damping=damping, dt_s=0.008, backend=backend)
        )
        tasks.append(eq)
    return out, tasks


def _moving_goal(k: int) -> np.ndarray:
    return np.array([0.55 + 0.1 * np.cos(0.01 * k), 0.40 * np.sin(0.004 * k), 0.3])


def test_moving_goal_and_desired_rate_are_read_live() -> None:
    (fast, ref), (eq_fast, eq_ref) = _controllers(_moving_goal(0), damping=0.01, gain=2.0)
    q = Q0.copy()
    frozen = 0
    for k in range(800):
        for eq in (eq_fast, eq_ref):
            eq.set_target(_moving_goal(k))
            rate = (_moving_goal(k + 1) - _moving_goal(k)) / 0.008
            eq.set_desired_rate(np.concatenate([rate, [0.0]]))
        cmd_a, a = fast.step(ArmObservation(t_s=k * 0.008, q_rad=q))
        cmd_b, b = ref.step(ArmObservation(t_s=k * 0.008, q_rad=q))
        assert a.mode == b.mode
        np.testing.assert_allclose(cmd_a.q_dot_radps, cmd_b.q_dot_radps, atol=1e-9, rtol=1e-9)
        frozen += a.mode != 1
        # the kernel's error is that of the live goal (not the one at construction)
        ee = ArmState.compute(ur5("nominal"), q).ee_position
        np.testing.assert_allclose(a.equality_error[:3], _moving_goal(k) - ee, atol=1e-12)
        q = q + 0.008 * cmd_b.q_dot_radps
    assert frozen > 50  # the column was engaged


@pytest.mark.parametrize("damping", [1e-2, 1e-3])
def test_near_singularity_same_decisions(damping: float) -> None:
    """An unreachable goal stretches the arm (a singularity): large, saturated velocities."""
    (fast, ref), _ = _controllers(np.array([1.3, 0.5, 0.3]), damping=damping, gain=3.0)
    q, qs = Q0.copy(), []
    for k in range(500):
        cmd, _ = ref.step(ArmObservation(t_s=k * 0.008, q_rad=q))
        qs.append(q)
        q = q + 0.008 * cmd.q_dot_radps
    ref.reset()
    saturated = 0
    for q in qs:
        a, b = fast.compute(q), ref.compute(q)
        assert a.mode == b.mode
        np.testing.assert_allclose(a.q_dot, b.q_dot, atol=1e-9, rtol=1e-9)
        saturated += a.scale < 1.0
    assert saturated > 50


def test_saturation_reproducer_of_issue_7() -> None:
    """UR5 nominal, one sphere, damping 0.001: on main the saturated velocity flipped sign
    while frozen and the clearance fell to -2.5 mm (380 violating steps). Now the saturated
    velocity is the one the tangent cone and the step guard see: no violation, either path."""
    from setbased.scenarios import parse_scenario

    data = {
        "platform": "arm",
        "name": "saturation-reproducer",
        "duration_s": 6.0,
        "robot": {"preset": "ur5-nominal", "start_q_rad": list(Q0)},
        "task": {"goal_m": [0.7936815, -0.5378342, 0.8870408], "gain_per_s": 2.0},
        "obstacles": [
            {
                "kind": "sphere",
                "name": "sphere",
                "center_m": [0.6006760, -0.4593710, 0.5345917],
                "radius_m": 0.08,
            }
        ],
        "controller": {"damping": 0.001, "band_m": 0.005},
    }
    scenario = parse_scenario(data, source="reproducer")
    for backend in ("fast", "reference"):
        run = simulate(scenario, backend=backend)
        m = compute_metrics(run)
        assert m["safe_set_violations"] == 0
        assert np.min(run.reference_clearance_m) >= -1e-9
        assert np.sum(run.frozen[:, 0] & (run.saturation < 0.1)) > 20  # heavy saturation, frozen
