"""Closed-loop simulation of the arm at the UR5's 125 Hz (Section 4.1, Fig. 4b).

:func:`build` turns a scenario into the platform contract's :class:`~setbased.contract.Assembly`
(the set-based :class:`~setbased.arm.controller.ArmController`, or a baseline, and the
:class:`~setbased.platforms.arm.ArmPlant`); :func:`simulate` runs it through the one closed loop
:func:`setbased.sim.loop.run_loop`. Each sample: the controller computes q_dot at q_des, q_dot
is integrated to q_des (q_des += q_dot dt), and q_des closes the kinematic loop, as in the
paper's Fig. 4b; the robot's joint controller makes the measured q follow q_des (q = q_des as in
the paper, or a first-order lag). The set-based tasks are therefore enforced on q_des; the
clearance metrics are computed on q, the arm's real position, so a lag that lets the arm cut
into a safe set shows there. Every array is preallocated; sample ``k`` holds the state at
``t_k`` and the controller output computed there (the last sample, at the final state, is the
controller's output there, not applied).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray
from setbased.arm.controller import ArmController, ArmStep, Backend
from setbased.arm.kinematics import ArmState
from setbased.arm.obstacles import ObstacleTask
from setbased.contract import ArmCommand, ArmObservation, Assembly, Controller, ProgressFn
from setbased.errors import UnsafeStartError
from setbased.platforms.arm import ArmPlant, ArmPlantState, JointTrackingParams
from setbased.scenarios.arm import ArmScenario
from setbased.sim.arm_build import build_controller
from setbased.sim.loop import run_loop
from setbased.sim.metrics import count_below, count_mode_switches, time_in_mode
from setbased.sim.results import SimulationResult

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "ArmAssembly",
    "ArmRecorder",
    "ArmResult",
    "build",
    "check",
    "compute_metrics",
    "save_series",
    "simulate",
]

#: What :func:`build` returns: the arm's plant state, observation, command and any record.
ArmAssembly = Assembly[ArmPlantState, ArmObservation, ArmCommand, object]

#: Clearance below which a step counts as a safe-set violation [m].
VIOLATION_M = -1e-3


@dataclass(frozen=True, eq=False)
class ArmResult(SimulationResult):
    """Recorded series of one arm run (T = steps + 1 samples, k set tasks, n joints).

    Attributes:
        scenario: The scenario that was run.
        backend: ``"reference"`` or ``"fast"`` (the set-based controller's path), or the
            baseline's name.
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

    platform: ClassVar[str] = "arm"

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

    def metrics(self) -> dict[str, Any]:
        """The run's metrics (:func:`compute_metrics`)."""
        return compute_metrics(self)

    def to_dataframe(self) -> pd.DataFrame:
        """One row per sample: ``time_s``, ``q_<i>_rad``, ``q_des_<i>_rad``,
        ``q_dot_<i>_radps`` (i = 1..n), ``ee_{x,y,z}_m``, ``mode``, ``fallback``,
        ``saturation`` and per set-based task ``<name>.value``, ``<name>.measured_value``,
        ``<name>.rate``, ``<name>.frozen`` (pandas)."""
        import pandas as pd

        cols: dict[str, Any] = {"time_s": self.time_s}
        for i in range(self.q.shape[1]):
            cols[f"q_{i + 1}_rad"] = self.q[:, i]
            cols[f"q_des_{i + 1}_rad"] = self.q_des[:, i]
            cols[f"q_dot_{i + 1}_radps"] = self.q_dot[:, i]
        for i, axis in enumerate("xyz"):
            cols[f"ee_{axis}_m"] = self.ee_position_m[:, i]
        cols["mode"] = self.mode
        cols["fallback"] = self.fallback
        cols["saturation"] = self.saturation
        for j, name in enumerate(self.set_names):
            cols[f"{name}.value"] = self.set_values[:, j]
            cols[f"{name}.measured_value"] = self.measured_set_values[:, j]
            cols[f"{name}.rate"] = self.set_rates[:, j]
            cols[f"{name}.frozen"] = self.frozen[:, j]
        frame: pd.DataFrame = pd.DataFrame(cols)
        return frame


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


def _baseline(scenario: ArmScenario) -> Controller[ArmObservation, ArmCommand, object]:
    """The baseline the scenario names, from :func:`setbased.baselines.make_controller`."""
    module = importlib.import_module("setbased.baselines")
    make = module.make_controller
    return cast(Controller[ArmObservation, ArmCommand, object], make(scenario))


def build(
    scenario: ArmScenario,
    *,
    controller: Controller[ArmObservation, ArmCommand, object] | None = None,
) -> ArmAssembly:
    """The scenario as a closed loop: controller, plant, initial state, period, steps.

    Args:
        scenario: A validated :class:`ArmScenario`.
        controller: None: the set-based :class:`ArmController` the scenario describes (or, when
            the scenario's ``controller`` names a baseline, that baseline via
            ``setbased.baselines.make_controller``); otherwise the given controller.

    Raises:
        UnsafeStartError: the start configuration violates a high-priority set-based task.
        ScenarioError: the scenario's controller cannot be built.
    """
    reference = build_controller(scenario, backend="reference")
    q0 = _start(scenario, reference)
    if controller is None:
        if scenario.controller_name == "setbased":
            controller = build_controller(scenario)
        else:
            controller = _baseline(scenario)
    plant = ArmPlant(tracking=JointTrackingParams(scenario.robot.tracking_time_constant_s))
    return Assembly(
        controller=controller,
        plant=plant,
        state0=ArmPlantState(q_rad=q0, q_des_rad=q0.copy()),
        dt_s=scenario.dt_s,
        steps=scenario.steps,
    )


class ArmRecorder:
    """Preallocated recording of an arm run (T = steps + 1 samples), the contract's
    :class:`~setbased.contract.Recorder`. Set-task values are the controller's when it is an
    :class:`ArmController`, else evaluated with the scenario's tasks (a baseline).

    Args:
        scenario: The scenario (its tasks are evaluated for a baseline's records).
        steps: Number of control periods (T = steps + 1 samples).
    """

    def __init__(self, scenario: ArmScenario, steps: int) -> None:
        ref = build_controller(scenario, backend="reference")
        self.chain = ref.chain
        self.sets = ref.set_tasks
        self.obstacles = [t for t in self.sets if isinstance(t, ObstacleTask)]
        self.equality = ref.stack.equality_tasks
        n, k, T = self.chain.n, len(self.sets), steps + 1
        m = sum(t.dim for t in self.equality)
        self.arrays: dict[str, Any] = {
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
            "mode": np.zeros(T, dtype=np.int64),
            "fallback": np.zeros(T, dtype=np.bool_),
            "saturation": np.ones(T),
            "obstacle_points_m": np.empty((T, len(self.obstacles), 3)),
            "frames_m": np.empty((T, n + 1, 3)),
        }

    def record(
        self,
        k: int,
        t_s: float,
        state: ArmPlantState,
        observation: ArmObservation,
        command: ArmCommand,
        decision: object,
        /,
    ) -> None:
        """Store sample ``k``."""
        rec = self.arrays
        measured = ArmState.compute(self.chain, state.q_rad)
        rec["q"][k], rec["q_des"][k] = state.q_rad, state.q_des_rad
        rec["q_dot"][k] = command.q_dot_radps
        rec["ee_position_m"][k], rec["ee_axis"][k] = measured.ee_position, measured.ee_axis
        for j, task in enumerate(self.sets):
            rec["measured_set_values"][k, j] = task.value(measured)
        for j, obstacle in enumerate(self.obstacles):
            rec["obstacle_points_m"][k, j] = measured.point_position(obstacle.point)
        rec["frames_m"][k] = measured.frames[:, :3, 3]
        if isinstance(decision, ArmStep):
            rec["equality_error"][k] = decision.equality_error
            rec["set_values"][k], rec["set_rates"][k] = decision.set_values, decision.set_rates
            rec["frozen"][k], rec["mode"][k] = decision.frozen, decision.mode
            rec["saturation"][k], rec["fallback"][k] = decision.scale, decision.fallback
            return
        seen = ArmState.compute(self.chain, observation.q_rad)
        q_dot = np.asarray(command.q_dot_radps, dtype=np.float64)
        if self.equality:
            rec["equality_error"][k] = np.concatenate([t.error(seen) for t in self.equality])
        for j, task in enumerate(self.sets):
            rec["set_values"][k, j] = task.value(seen)
            rec["set_rates"][k, j] = float(task.jacobian(seen) @ q_dot)


def simulate(
    scenario: ArmScenario,
    *,
    progress: ProgressFn | None = None,
    controller: Controller[ArmObservation, ArmCommand, object] | None = None,
    backend: Backend | None = None,
) -> ArmResult:
    """Run an arm scenario for its fixed duration (:func:`build` through ``run_loop``).

    Args:
        scenario: A validated :class:`ArmScenario`.
        progress: Called as ``progress(done, total)`` every 250 steps and at the end.
        controller: As in :func:`build` (None: the scenario's controller).
        backend: Backend of the set-based controller (``"auto"``, ``"reference"``,
            ``"fast"``); None uses the scenario's ``controller.backend``. Ignored when a
            controller is given.

    Raises:
        UnsafeStartError: the start configuration violates a high-priority set-based task.
    """
    if controller is None and backend is not None and scenario.controller_name == "setbased":
        controller = build_controller(scenario, backend=backend)
    assembly = build(scenario, controller=controller)
    ctl = assembly.controller
    ctl.reset()
    steps, dt = assembly.steps, assembly.dt_s
    recorder = ArmRecorder(scenario, steps)

    def throttled(done: int, total: int) -> None:
        if progress is not None and (done % 250 == 0 or done == total):
            progress(done, total)

    if progress is not None:
        progress(0, steps)
    final, _ = run_loop(
        ctl,
        assembly.plant,
        assembly.state0,
        dt_s=dt,
        steps=steps,
        recorder=recorder,
        progress=throttled if progress is not None else None,
    )
    observation = assembly.plant.observe(final, steps * dt)
    command, decision = ctl.step(observation)  # the last sample: output at the final state
    recorder.record(steps, steps * dt, final, observation, command, decision)
    sets = recorder.sets
    backend_name = ctl.backend if isinstance(ctl, ArmController) else scenario.controller_name
    return ArmResult(
        scenario=scenario,
        backend=backend_name,
        time_s=np.arange(steps + 1, dtype=np.float64) * dt,
        set_names=tuple(t.name for t in sets),
        set_lower=np.array([t.lower for t in sets]),
        set_upper=np.array([t.upper for t in sets]),
        is_obstacle=np.array([isinstance(t, ObstacleTask) for t in sets], dtype=np.bool_),
        **recorder.arrays,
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
