"""Closed-loop simulation of the arm at the UR5's 125 Hz (Section 4.1, Fig. 4b).

Each sample: the controller computes q_dot at q_des, q_dot is integrated to q_des
(q_des += q_dot dt), and q_des closes the kinematic loop, as in the paper's Fig. 4b; the
robot's joint controller makes the measured q follow q_des (q = q_des as in the paper, or a
first-order lag, :mod:`setbased.platforms.arm`). The set-based tasks are therefore enforced on
q_des; the clearance metrics are computed on q, the arm's real position, so a lag that lets
the arm cut into a safe set shows there. Every array is preallocated; sample ``k`` holds the
state at ``t_k`` and the controller output computed there.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray
from setbased.arm.controller import ArmController, Backend
from setbased.arm.kinematics import ArmState
from setbased.arm.obstacles import ObstacleTask
from setbased.contract import ProgressFn
from setbased.errors import UnsafeStartError
from setbased.platforms.arm import JointTrackingParams, track_joints
from setbased.scenarios.arm import ArmScenario
from setbased.sim.arm_build import build_controller
from setbased.sim.metrics import count_below, count_mode_switches, time_in_mode

__all__ = ["ArmResult", "check", "compute_metrics", "save_series", "simulate"]

#: Clearance below which a step counts as a safe-set violation [m].
VIOLATION_M = -1e-3


@dataclass(frozen=True, eq=False)
class ArmResult:
    """Recorded series of one arm run (T = steps + 1 samples, k set tasks, n joints).

    Attributes:
        scenario: The scenario that was run.
        backend: ``"reference"`` or ``"fast"``.
        time_s: Sample times [s], shape (T,).
        q: Measured joint angles [rad], shape (T, n).
        q_des: Joint references [rad], shape (T, n); the controller runs at q_des.
        q_dot: Saturated joint velocity commanded at each sample [rad/s], shape (T, n).
        ee_position_m: End-effector position at q [m], shape (T, 3).
        ee_axis: End-effector axis nu at q, shape (T, 3).
        equality_error: sigma_tilde of the equality task at q_des, shape (T, m).
        set_names: Names of the set-based tasks, length k.
        set_values: sigma of each set-based task at q_des (what the controller sees),
            shape (T, k).
        measured_set_values: sigma of each set-based task at the measured q, shape (T, k)
            (equal to ``set_values`` without a tracking lag).
        set_rates: Their rates J q_dot of the applied (saturated) q_dot, shape (T, k).
        set_lower, set_upper: Bounds, shape (k,).
        is_obstacle: Which set tasks are obstacles (clearance = sigma - R_s), shape (k,).
        frozen: Frozen flags, shape (T, k).
        mode: Active mode number, shape (T,).
        fallback: True where the all-frozen fallback was used (see
            ``StackStep.fallback``), shape (T,).
        saturation: Joint-speed scale factor, shape (T,).
        obstacle_points_m: Base-frame position of each obstacle's watched point at q [m],
            shape (T, k_obstacles, 3).
        frames_m: Origins of frames 0..n (for drawing the arm) [m], shape (T, n+1, 3).
    """

    scenario: ArmScenario
    backend: str
    time_s: FloatArray
    q: FloatArray
    q_des: FloatArray
    q_dot: FloatArray
    ee_position_m: FloatArray
    ee_axis: FloatArray
    equality_error: FloatArray
    set_names: tuple[str, ...]
    set_values: FloatArray
    measured_set_values: FloatArray
    set_rates: FloatArray
    set_lower: FloatArray
    set_upper: FloatArray
    is_obstacle: NDArray[np.bool_]
    frozen: NDArray[np.bool_]
    mode: NDArray[np.int64]
    fallback: NDArray[np.bool_]
    saturation: FloatArray
    obstacle_points_m: FloatArray
    frames_m: FloatArray

    @property
    def clearance_m(self) -> FloatArray:
        """Distance minus R_s at the measured q for every obstacle task [m], shape
        (T, k_obstacles)."""
        obstacle = self.is_obstacle
        out: FloatArray = self.measured_set_values[:, obstacle] - self.set_lower[obstacle]
        return out

    @property
    def reference_clearance_m(self) -> FloatArray:
        """Distance minus R_s at q_des (the kinematic loop) [m], shape (T, k_obstacles)."""
        out: FloatArray = self.set_values[:, self.is_obstacle] - self.set_lower[self.is_obstacle]
        return out


def check(scenario: ArmScenario) -> None:
    """Build the scenario's controller and check its start state, without simulating.

    Raises:
        ScenarioError: the controller cannot be built from the scenario (e.g. a set narrower
            than twice the band), naming the field.
        UnsafeStartError: the start configuration violates a high-priority set-based task
            (inside an obstacle's safe set, outside a joint limit), as :func:`simulate` does.
    """
    _start(scenario, build_controller(scenario, backend="reference"))


def _start(scenario: ArmScenario, controller: ArmController) -> FloatArray:
    """The start configuration, checked against the high-priority set-based tasks."""
    q = np.array(scenario.robot.start_q_rad, dtype=np.float64)
    try:
        controller.check_start(q)
    except UnsafeStartError as exc:  # name the scenario as well as the task
        raise UnsafeStartError(f"{scenario.name}: {exc.field}", exc.value, exc.problem) from None
    return q


def simulate(
    scenario: ArmScenario, *, progress: ProgressFn | None = None, backend: Backend | None = None
) -> ArmResult:
    """Run an arm scenario for its fixed duration.

    Args:
        scenario: A validated :class:`ArmScenario`.
        progress: Called as ``progress(done, total)`` every 250 steps.
        backend: Controller backend (``"reference"`` TaskStack, ``"fast"`` numba, ``"auto"``);
            None uses the scenario's ``controller.backend``.

    Raises:
        UnsafeStartError: the start configuration violates a high-priority set-based task.
    """
    controller = build_controller(scenario, backend=backend or scenario.controller.backend)
    chain = controller.chain
    q = _start(scenario, controller)
    steps, dt, n = scenario.steps, scenario.dt_s, chain.n
    tracking = JointTrackingParams(scenario.robot.tracking_time_constant_s)
    sets = controller.set_tasks
    k = len(sets)
    obstacles = [t for t in sets if isinstance(t, ObstacleTask)]
    T = steps + 1
    m = sum(t.dim for t in controller.stack.equality_tasks)
    rec: dict[str, Any] = {
        "q": np.empty((T, n)),
        "q_des": np.empty((T, n)),
        "q_dot": np.empty((T, n)),
        "ee_position_m": np.empty((T, 3)),
        "ee_axis": np.empty((T, 3)),
        "equality_error": np.empty((T, m)),
        "set_values": np.empty((T, k)),
        "measured_set_values": np.empty((T, k)),
        "set_rates": np.empty((T, k)),
        "frozen": np.zeros((T, k), dtype=np.bool_),
        "mode": np.empty(T, dtype=np.int64),
        "fallback": np.zeros(T, dtype=np.bool_),
        "saturation": np.empty(T),
        "obstacle_points_m": np.empty((T, len(obstacles), 3)),
        "frames_m": np.empty((T, n + 1, 3)),
    }
    q_des = q.copy()
    for i in range(T):
        out = controller.step(q_des)  # the kinematic loop is closed on q_des (Fig. 4b)
        state = ArmState.compute(chain, q)
        rec["q"][i], rec["q_des"][i], rec["q_dot"][i] = q, q_des, out.q_dot
        rec["ee_position_m"][i], rec["ee_axis"][i] = state.ee_position, state.ee_axis
        rec["equality_error"][i] = out.equality_error
        rec["set_values"][i], rec["set_rates"][i] = out.set_values, out.set_rates
        rec["frozen"][i], rec["mode"][i], rec["saturation"][i] = out.frozen, out.mode, out.scale
        rec["fallback"][i] = out.fallback
        for j, task in enumerate(sets):
            rec["measured_set_values"][i, j] = task.value(state)
        for j, obstacle in enumerate(obstacles):
            rec["obstacle_points_m"][i, j] = state.point_position(obstacle.point)
        rec["frames_m"][i] = state.frames[:, :3, 3]
        if i < steps:
            q_des = q_des + out.q_dot * dt
            q = track_joints(q, q_des, dt_s=dt, params=tracking)
        if progress is not None and (i % 250 == 0 or i == steps):
            progress(min(i, steps), steps)
    return ArmResult(
        scenario=scenario,
        backend=controller.backend,
        time_s=np.arange(T, dtype=np.float64) * dt,
        set_names=tuple(t.name for t in sets),
        set_lower=np.array([t.lower for t in sets]),
        set_upper=np.array([t.upper for t in sets]),
        is_obstacle=np.array([isinstance(t, ObstacleTask) for t in sets], dtype=np.bool_),
        **rec,
    )


def compute_metrics(result: ArmResult) -> dict[str, Any]:
    """The metrics of ``metrics.json`` (keys documented in ``docs/arm.md``)."""
    sc = result.scenario
    dt = sc.dt_s
    clearance = result.clearance_m
    obstacle_frozen = result.frozen[:, result.is_obstacle]
    err = result.equality_error[-1]
    position_error = float(np.linalg.norm(err[:3]))
    fov_error = float(np.linalg.norm(err[3:]))
    converged = position_error < sc.task.position_tolerance_m and fov_error < sc.task.fov_tolerance
    lo, hi = result.set_lower, result.set_upper
    values = result.measured_set_values
    below = np.maximum(lo - values, values - hi)  # > 0 outside [lo, hi]
    return {
        "scenario": sc.name,
        "platform": "arm",
        "backend": result.backend,
        "steps": int(result.time_s.shape[0] - 1),
        "duration_s": float(result.time_s[-1]),
        "min_clearance_m": float(np.min(clearance)) if clearance.size else float("inf"),
        "min_reference_clearance_m": float(np.min(result.reference_clearance_m))
        if clearance.size
        else float("inf"),
        "safe_set_violations": count_below(clearance, VIOLATION_M) if clearance.size else 0,
        "safe_set_violation_tolerance_m": -VIOLATION_M,
        "set_task_violations": int(np.count_nonzero(np.any(below > -VIOLATION_M, axis=1)))
        if below.size
        else 0,
        "mode_switches": count_mode_switches(result.mode),
        "time_in_avoidance_s": time_in_mode(np.any(obstacle_frozen, axis=1), dt)
        if obstacle_frozen.size
        else 0.0,
        "time_any_frozen_s": time_in_mode(result.mode != 1, dt),
        "fallback_steps": int(np.count_nonzero(result.fallback)),
        "min_saturation_scale": float(np.min(result.saturation)),
        "final_position_error_m": position_error,
        "final_fov_error": fov_error,
        "converged": bool(converged),
    }


def save_series(result: ArmResult, out_dir: Path) -> list[Path]:
    """Write ``series.npz`` (keys documented in ``docs/arm.md``)."""
    path = out_dir / "series.npz"
    np.savez_compressed(
        path,
        time_s=result.time_s,
        q=result.q,
        q_des=result.q_des,
        q_dot=result.q_dot,
        ee_position_m=result.ee_position_m,
        ee_axis=result.ee_axis,
        equality_error=result.equality_error,
        set_names=np.array(result.set_names, dtype=str),
        set_values=result.set_values,
        measured_set_values=result.measured_set_values,
        set_rates=result.set_rates,
        set_lower=result.set_lower,
        set_upper=result.set_upper,
        frozen=result.frozen,
        mode=result.mode,
        fallback=result.fallback,
        saturation=result.saturation,
        clearance_m=result.clearance_m,
        reference_clearance_m=result.reference_clearance_m,
    )
    return [path]
