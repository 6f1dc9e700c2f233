"""Closed-loop simulation of a model-file arm (kinematic or MuJoCo physics plant) (extension).

``build(scenario)`` returns an :class:`~setbased.contract.Assembly` (the set-based
:class:`~setbased.arm.mjcontrol.MjArmController`, the scenario's plant, the start state);
``simulate`` runs it through :func:`setbased.sim.loop.run_loop` with a recorder that also
measures, independently of the controller, the whole-body clearance at the *simulated*
configuration: MuJoCo's distance of every robot geom to every obstacle geom and of every
listed self pair (no broad phase), the tracking error |q_des - q| and the contacts.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray
from setbased.arm.collision import pair_distance
from setbased.arm.mjcontrol import MjArmController, MjArmRecord
from setbased.arm.mjmodel import MjArm
from setbased.contract import ArmCommand, ArmObservation, Assembly, Controller, ProgressFn
from setbased.errors import InvalidParameterError, UnsafeStartError
from setbased.scenarios.arm_model import ArmModelScenario
from setbased.sim.arm_model_plant import MjKinematicPlant, MjPhysicsPlant, MjPlantState
from setbased.sim.arm_model_scene import Scene, build_scene
from setbased.sim.loop import run_loop
from setbased.sim.metrics import count_mode_switches
from setbased.sim.results import SimulationResult

__all__ = [
    "VIOLATION_M",
    "MjArmAssembly",
    "MjArmController",
    "MjArmResult",
    "SceneProbe",
    "build",
    "build_controller",
    "build_scene",
    "check",
    "check_start",
    "compute_metrics",
    "save_series",
    "simulate",
]

#: A pair counts as violated when its distance is this far below its safe distance [m].
VIOLATION_M = 1e-3

#: What :func:`build` returns: the model-file arm's plant state, observation, command and
#: any record.
MjArmAssembly = Assembly[MjPlantState, ArmObservation, ArmCommand, object]


def build_controller(scenario: ArmModelScenario, scene: Scene) -> MjArmController:
    """The scenario's set-based controller on ``scene``."""
    ctl = scenario.control
    return MjArmController(
        scene.arm,
        site=scene.site,
        goal_m=scenario.task.goal_m,
        pairs=scene.pairs,
        gain_per_s=scenario.task.gain_per_s,
        axis=scenario.task.axis,
        joint_limit_margin_rad=ctl.joint_limit_margin_rad,
        damping=ctl.damping,
        band=ctl.band,
        dt_s=scenario.dt_s,
        pruning=ctl.pruning,
        activation_m=ctl.activation_m,
        activation_rad=ctl.activation_rad,
        slots=ctl.slots,
        obstacle_motion=scene.motion,
    )


def build(
    scenario: ArmModelScenario,
    *,
    controller: Controller[ArmObservation, ArmCommand, Any] | None = None,
    scene: Scene | None = None,
) -> MjArmAssembly:
    """Controller, plant and start state of the scenario (contract ``build``).

    Args:
        scenario: A validated scenario.
        controller: None: the set-based controller (or the baseline the scenario's
            ``controller`` key names); otherwise this controller.
        scene: A scene already built from the scenario (saves loading the model twice).
    """
    scene = scene or build_scene(scenario)
    if controller is None:
        if scenario.controller == "mink":
            from setbased.sim.arm_model_mink import MinkArmController

            controller = MinkArmController.from_scene(scene, scenario)
        else:
            controller = build_controller(scenario, scene)
    plant: MjKinematicPlant | MjPhysicsPlant
    if scenario.model.plant == "physics":
        plant = MjPhysicsPlant(
            scene,
            actuation=scenario.model.actuation,
            feedforward=scenario.model.servo_feedforward,
        )
    else:
        plant = MjKinematicPlant(scene)
    q0 = np.array(scenario.model.start_q_rad, dtype=np.float64)
    return Assembly(
        controller=controller,
        plant=plant,
        state0=plant.initial_state(q0),
        dt_s=scenario.dt_s,
        steps=scenario.steps,
    )


def check(scenario: ArmModelScenario) -> None:
    """Load the model, resolve every name, and check the start is collision-free.

    Raises:
        ModelLoadError: the model file does not load.
        InvalidParameterError: an unknown joint, site, body or geom name.
        UnsafeStartError: the start is closer than a safe distance to an obstacle or itself.
    """
    check_start(scenario, build_controller(scenario, build_scene(scenario)))


def check_start(scenario: ArmModelScenario, controller: MjArmController) -> None:
    """The start check of :func:`check` and :func:`simulate`: the scenario's start
    ``model.start_q_rad`` against ``controller``'s pairs and joint-limit sets (a controller
    built from this scenario, or from one that differs only in its start).

    Raises:
        UnsafeStartError: a pair closer than its safe distance or a joint outside its limit
            task's set at the start (the field names the scenario and the pair or task).
    """
    try:
        controller.check_start(np.array(scenario.model.start_q_rad, dtype=np.float64))
    except UnsafeStartError as exc:
        raise UnsafeStartError(
            f"{scenario.name}: pair {exc.field}", exc.value, exc.problem
        ) from None


@dataclass(frozen=True, eq=False)
class MjArmResult(SimulationResult):
    """Recorded series of one model-file arm run (T steps, n joints, P pairs).

    Attributes:
        scenario: The scenario.
        controller: ``"setbased"`` or the baseline's name.
        pair_names: Names of the collision pairs, length P.
        pair_kinds: ``"obstacle"`` or ``"self"`` per pair.
        safe_distance_m: Each pair's safe distance [m], shape (P,).
        time_s: Sample times [s], shape (T,).
        q_des: Joint reference [rad], shape (T, n).
        q: Simulated joints [rad], shape (T, n).
        q_dot: Commanded joint velocity [rad/s], shape (T, n).
        ee_position_m: Site position at q [m], shape (T, 3).
        position_error_m: |goal - p| at q [m], shape (T,).
        clearance_m: Distance minus safe distance of every pair at q, measured by MuJoCo for
            all pairs [m], shape (T, P).
        controller_distance_m: Each pair's distance as the controller saw it (at q_des;
            NaN where the broad phase left the pair unmeasured) [m], shape (T, P).
        frozen: Frozen flag per pair, shape (T, P).
        mode: Stack mode number, shape (T,) (0 for a baseline).
        tracking_error_rad: max_i |q_des_i - q_i| [rad], shape (T,).
        contacts: Robot-obstacle contacts in the physics engine, shape (T,).
        joint_torque_nm: Largest |actuation| of each joint over each period in the physics
            engine (servo plus gravity compensation) [N m; N for a slide joint], shape
            (T, n) (zeros for the kinematic plant).
        saturation: Joint-speed scale factor, shape (T,).
        overflow: Near pairs or joint-limit sides that found no stack slot, shape (T,).
        body_positions_m: World positions of every body at q [m], shape (T, nbody, 3).
        mocap_positions_m: Positions of the moving obstacles [m], shape (T, nmocap, 3).
    """

    platform: ClassVar[str] = "arm"

    scenario: ArmModelScenario
    controller: str
    pair_names: tuple[str, ...]
    pair_kinds: tuple[str, ...]
    safe_distance_m: FloatArray
    time_s: FloatArray
    q_des: FloatArray
    q: FloatArray
    q_dot: FloatArray
    ee_position_m: FloatArray
    position_error_m: FloatArray
    clearance_m: FloatArray
    controller_distance_m: FloatArray
    frozen: NDArray[np.bool_]
    mode: NDArray[np.int64]
    tracking_error_rad: FloatArray
    contacts: NDArray[np.int64]
    joint_torque_nm: FloatArray
    saturation: FloatArray
    overflow: NDArray[np.int64]
    body_positions_m: FloatArray
    mocap_positions_m: FloatArray

    @property
    def min_clearance_m(self) -> FloatArray:
        """Whole-body minimum clearance over all pairs at each sample [m], shape (T,)."""
        out: FloatArray = np.min(self.clearance_m, axis=1)
        return out

    def metrics(self) -> dict[str, Any]:
        """The run's metrics (:func:`compute_metrics`, ``metrics.json``)."""
        return compute_metrics(self)

    def to_dataframe(self) -> Any:
        """One row per sample: time, errors, minimum clearance, mode, and q / q_des columns."""
        import pandas as pd

        cols: dict[str, Any] = {
            "time_s": self.time_s,
            "position_error_m": self.position_error_m,
            "min_clearance_m": self.min_clearance_m,
            "tracking_error_rad": self.tracking_error_rad,
            "contacts": self.contacts,
            "mode": self.mode,
            "frozen_pairs": self.frozen.sum(axis=1),
            "saturation": self.saturation,
        }
        for i in range(self.q.shape[1]):
            cols[f"q{i + 1}_rad"] = self.q[:, i]
            cols[f"q_des{i + 1}_rad"] = self.q_des[:, i]
        return pd.DataFrame(cols)


class SceneProbe:
    """MuJoCo's measurement of a scene at a configuration, independent of any controller.

    Its own :class:`~setbased.arm.mjmodel.MjArm` (own ``MjData``) on the scene's model: the
    simulator's recorder measures the simulated q with it, the Gymnasium env the observed q.

    Args:
        scene: The scene (model, end-effector site, pairs, obstacle motion).
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        arm = scene.arm
        self.arm = MjArm(arm.model, joints=list(arm.joint_names))
        self.site = arm.site_id(scene.site)

    def place(self, q: FloatArray, t_s: float) -> None:
        """Forward kinematics at ``q`` [rad] with the moving obstacles where they are at
        ``t_s`` [s]; the other methods read this placement."""
        motion = self.scene.motion
        self.arm.state(q, mocap_pos_m=None if motion is None else motion(t_s))

    def clearances_m(self) -> FloatArray:
        """Distance minus safe distance of every pair, measured by MuJoCo [m], shape (P,)."""
        return np.array(
            [pair_distance(self.arm, p).distance_m - p.safe_distance_m for p in self.scene.pairs],
            dtype=np.float64,
        )

    def ee_position_m(self) -> FloatArray:
        """Position of the end-effector site [m], shape (3,)."""
        out: FloatArray = self.arm.data.site_xpos[self.site].copy()
        return out


class _Recorder:
    """Preallocated recorder; measures every pair at the simulated q with its own MjData."""

    def __init__(self, scene: Scene, steps: int) -> None:
        self.scene = scene
        arm = scene.arm
        self.probe = SceneProbe(scene)
        n, p = arm.n, len(scene.pairs)
        nb, nm = arm.model.nbody, arm.model.nmocap
        self.rows = {
            "time_s": np.zeros(steps),
            "q_des": np.zeros((steps, n)),
            "q": np.zeros((steps, n)),
            "q_dot": np.zeros((steps, n)),
            "ee_position_m": np.zeros((steps, 3)),
            "clearance_m": np.zeros((steps, p)),
            "controller_distance_m": np.full((steps, p), np.nan),
            "frozen": np.zeros((steps, p), dtype=np.bool_),
            "mode": np.zeros(steps, dtype=np.int64),
            "tracking_error_rad": np.zeros(steps),
            "contacts": np.zeros(steps, dtype=np.int64),
            "joint_torque_nm": np.zeros((steps, n)),
            "saturation": np.ones(steps),
            "overflow": np.zeros(steps, dtype=np.int64),
            "body_positions_m": np.zeros((steps, nb, 3)),
            "mocap_positions_m": np.zeros((steps, nm, 3)),
        }
        self.count = 0

    def record(
        self,
        k: int,
        t_s: float,
        state: MjPlantState,
        observation: ArmObservation,
        command: ArmCommand,
        decision: Any,
        /,
    ) -> None:
        r, probe = self.rows, self.probe
        q = state.qpos[probe.arm.qpos_adr]
        probe.place(q, t_s)
        r["time_s"][k] = t_s
        r["q_des"][k], r["q"][k], r["q_dot"][k] = state.q_des_rad, q, command.q_dot_radps
        r["ee_position_m"][k] = probe.ee_position_m()
        r["clearance_m"][k] = probe.clearances_m()
        if isinstance(decision, MjArmRecord):
            r["controller_distance_m"][k] = np.where(
                decision.measured, decision.pair_distance_m, np.nan
            )
            r["frozen"][k] = decision.pair_frozen
            r["mode"][k] = decision.mode
            r["saturation"][k] = decision.scale
            r["overflow"][k] = decision.overflow
        r["tracking_error_rad"][k] = float(np.max(np.abs(state.q_des_rad - q)))
        r["contacts"][k] = state.contacts
        if state.peak_force is not None:
            r["joint_torque_nm"][k] = state.peak_force
        r["body_positions_m"][k] = probe.arm.data.xpos
        r["mocap_positions_m"][k] = probe.arm.data.mocap_pos
        self.count = k + 1


def simulate(
    scenario: ArmModelScenario,
    *,
    progress: ProgressFn | None = None,
    controller: Controller[ArmObservation, ArmCommand, Any] | None = None,
) -> MjArmResult:
    """Run the scenario (contract ``simulate``).

    Raises:
        ModelLoadError, InvalidParameterError: see :func:`check`.
        UnsafeStartError: the start is in collision (set-based controller only).
    """
    if not isinstance(scenario, ArmModelScenario):
        raise InvalidParameterError("scenario", type(scenario).__name__, "must be ArmModelScenario")
    scene = build_scene(scenario)
    assembly = build(scenario, controller=controller, scene=scene)
    ctl = assembly.controller
    if isinstance(ctl, MjArmController):
        check_start(scenario, ctl)
    ctl.reset()
    recorder = _Recorder(scene, assembly.steps)
    _, done = run_loop(
        ctl,
        assembly.plant,
        assembly.state0,
        dt_s=assembly.dt_s,
        steps=assembly.steps,
        recorder=recorder,
        progress=progress,
    )
    rows = {key: value[:done] for key, value in recorder.rows.items()}
    goal = np.array(scenario.task.goal_m)
    name = "setbased" if isinstance(ctl, MjArmController) else scenario.controller
    return MjArmResult(
        scenario=scenario,
        controller=name,
        pair_names=tuple(p.name for p in scene.pairs),
        pair_kinds=tuple(p.kind for p in scene.pairs),
        safe_distance_m=np.array([p.safe_distance_m for p in scene.pairs]),
        position_error_m=np.linalg.norm(rows["ee_position_m"] - goal, axis=1),
        **rows,
    )


def compute_metrics(result: MjArmResult) -> dict[str, Any]:
    """The metrics of ``metrics.json`` (keys documented in ``docs/arm_model.md``)."""
    sc = result.scenario
    clearance = result.clearance_m
    obstacle = np.array([k == "obstacle" for k in result.pair_kinds], dtype=np.bool_)
    final_error = float(result.position_error_m[-1])
    ever_frozen = np.any(result.frozen, axis=0)

    def minimum(mask: NDArray[np.bool_]) -> float:
        return float(np.min(clearance[:, mask])) if np.any(mask) else float("inf")

    return {
        "scenario": sc.name,
        "platform": "arm",
        "controller": result.controller,
        "plant": sc.model.plant,
        "steps": int(result.time_s.shape[0]),
        "duration_s": float(result.time_s[-1] + sc.dt_s),
        "pairs": int(clearance.shape[1]),
        "min_clearance_m": minimum(np.ones_like(obstacle)),
        "min_obstacle_clearance_m": minimum(obstacle),
        "min_self_clearance_m": minimum(~obstacle),
        "safe_set_violations": int(np.count_nonzero(np.any(clearance < -VIOLATION_M, axis=1))),
        "safe_set_violation_tolerance_m": VIOLATION_M,
        "contact_steps": int(np.count_nonzero(result.contacts)),
        "max_tracking_error_rad": float(np.max(result.tracking_error_rad)),
        "max_joint_torque_nm": float(np.max(result.joint_torque_nm)),
        "mode_switches": count_mode_switches(result.mode),
        "pairs_ever_frozen": int(np.count_nonzero(ever_frozen)),
        "min_saturation_scale": float(np.min(result.saturation)),
        "slot_overflow_steps": int(np.count_nonzero(result.overflow)),
        "final_position_error_m": final_error,
        "converged": bool(final_error < sc.task.position_tolerance_m),
    }


def save_series(result: MjArmResult, out_dir: Path) -> list[Path]:
    """Write ``series.npz`` (keys documented in ``docs/arm_model.md``)."""
    path = out_dir / "series.npz"
    np.savez_compressed(
        path,
        time_s=result.time_s,
        q=result.q,
        q_des=result.q_des,
        q_dot=result.q_dot,
        ee_position_m=result.ee_position_m,
        position_error_m=result.position_error_m,
        pair_names=np.array(result.pair_names, dtype=str),
        safe_distance_m=result.safe_distance_m,
        clearance_m=result.clearance_m,
        controller_distance_m=result.controller_distance_m,
        frozen=result.frozen,
        mode=result.mode,
        tracking_error_rad=result.tracking_error_rad,
        contacts=result.contacts,
        joint_torque_nm=result.joint_torque_nm,
    )
    return [path]
