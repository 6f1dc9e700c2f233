"""Plants of a model-file arm: kinematic integration and MuJoCo physics (extension).

Both close the loop as the paper's Fig. 4b: the command q_dot is integrated into the joint
reference q_des (q_des += q_dot dt) and the controller observes q_des. The kinematic plant
sets q = q_des (the paper's assumption); the physics plant makes the robot's servos
(position: ctrl = q_des; velocity: ctrl = q_dot) drive the MuJoCo model with gravity for
``dt_s / timestep`` physics steps, so q lags q_des, sags under gravity and touches what it
hits. The state is an immutable record; ``step`` copies it into the plant's own ``MjData``.

Velocity feed-forward (extension, ``feedforward=True``): the position servo's reference is
led by ``(kv / kp) q_dot``, so its force ``kp (q_ref + (kv / kp) q_dot - q) - kv q_dot_meas``
is the PD law ``kp (q_ref - q) + kv (q_dot - q_dot_meas)`` that tracks a moving reference
without the steady lag ``(kv / kp) q_dot`` of a plain position servo. The engine still
integrates every force: nothing is set to the reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from setbased._validation import FloatArray, positive_float
from setbased.contract import ArmCommand, ArmObservation
from setbased.sim.arm_model_scene import Scene

__all__ = ["MjKinematicPlant", "MjPhysicsPlant", "MjPlantState", "robot_obstacle_contacts"]


@dataclass(frozen=True)
class MjPlantState:
    """State of a model-file arm.

    Attributes:
        t_s: Time [s].
        q_des_rad: Joint reference of the controlled joints [rad], shape (n,).
        qpos: The model's full generalised positions, shape (nq,).
        qvel: The model's full generalised velocities, shape (nv,).
        contacts: Robot-obstacle contacts at the end of the last physics step.
        peak_force: Largest |actuation| of each controlled joint over the last period (servo
            plus gravity compensation, ``qfrc_actuator``) [N m; N for a slide joint],
            shape (n,); None for the kinematic plant.
    """

    t_s: float
    q_des_rad: FloatArray
    qpos: FloatArray
    qvel: FloatArray
    contacts: int = 0
    peak_force: FloatArray | None = None


def robot_obstacle_contacts(scene: Scene, data: object) -> int:
    """Number of active contacts between a robot geom and an obstacle geom."""
    obstacles = set(scene.obstacle_geoms)
    contact = data.contact  # type: ignore[attr-defined]
    count = 0
    for i in range(int(data.ncon)):  # type: ignore[attr-defined]
        g1, g2 = int(contact.geom1[i]), int(contact.geom2[i])
        if (g1 in obstacles) != (g2 in obstacles):
            count += 1
    return count


class MjKinematicPlant:
    """q = q_des: the joint reference integrated, as the paper assumes (Section 4.1)."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene

    def initial_state(self, q0_rad: FloatArray) -> MjPlantState:
        """The state at rest at ``q0_rad``."""
        arm = self.scene.arm
        return MjPlantState(0.0, arm.check_q(q0_rad), arm.qpos(q0_rad), np.zeros(arm.model.nv))

    def step(self, state: MjPlantState, command: ArmCommand, dt_s: float, /) -> MjPlantState:
        """Integrate q_des one period (returns a new state)."""
        dt = positive_float("dt_s", dt_s)
        q_des = state.q_des_rad + command.q_dot_radps * dt
        arm = self.scene.arm
        qvel = np.zeros(arm.model.nv)
        qvel[arm.dof_adr] = command.q_dot_radps
        return MjPlantState(state.t_s + dt, q_des, arm.qpos(q_des), qvel)

    def observe(self, state: MjPlantState, t_s: float, /) -> ArmObservation:
        """The controller sees q_des (Fig. 4b)."""
        return ArmObservation(t_s=t_s, q_rad=state.q_des_rad.copy())


class MjPhysicsPlant:
    """The MuJoCo model with gravity, driven through its servos.

    Args:
        scene: The scene (model with servos, obstacles, motion).
        actuation: ``"position"`` (ctrl = q_des) or ``"velocity"`` (ctrl = q_dot).
        observe: ``"reference"`` (the controller sees q_des, Fig. 4b) or ``"measured"``
            (it sees the simulated q).
        feedforward: Lead a position servo's reference by ``(kv / kp) q_dot`` (extension,
            see the module docstring); False: ctrl = q_des.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        actuation: Literal["position", "velocity"] = "position",
        observe: Literal["reference", "measured"] = "reference",
        feedforward: bool = True,
    ) -> None:
        import mujoco

        self.mujoco = mujoco
        self.scene = scene
        self.model = scene.arm.model
        self.data = mujoco.MjData(self.model)
        self.actuation = actuation
        self.observed = observe
        self._act = np.array(scene.actuators, dtype=np.int64)
        self.feedforward = bool(feedforward)
        self._dofs = np.array(scene.arm.dof_adr, dtype=np.int64)
        kp = self.model.actuator_gainprm[self._act, 0]
        kv = -self.model.actuator_biasprm[self._act, 2]
        self._lead_s: FloatArray = np.where(kp > 0.0, kv / np.where(kp > 0.0, kp, 1.0), 0.0)

    def initial_state(self, q0_rad: FloatArray) -> MjPlantState:
        """At rest at ``q0_rad``."""
        arm = self.scene.arm
        return MjPlantState(0.0, arm.check_q(q0_rad), arm.qpos(q0_rad), np.zeros(self.model.nv))

    def step(self, state: MjPlantState, command: ArmCommand, dt_s: float, /) -> MjPlantState:
        """Run the physics for one control period (returns a new state)."""
        dt = positive_float("dt_s", dt_s)
        m, d = self.model, self.data
        d.qpos[:] = state.qpos
        d.qvel[:] = state.qvel
        d.time = state.t_s
        q_des = state.q_des_rad + command.q_dot_radps * dt
        substeps = max(1, round(dt / m.opt.timestep))
        d.ctrl[:] = 0.0
        motion = self.scene.motion
        lead = self._lead_s * command.q_dot_radps if self.feedforward else 0.0
        peak = np.zeros(self._act.shape[0])
        for k in range(substeps):
            frac = (k + 1) / substeps
            if self.actuation == "position":  # reference ramps over the period
                d.ctrl[self._act] = state.q_des_rad + command.q_dot_radps * dt * frac + lead
            else:
                d.ctrl[self._act] = command.q_dot_radps
            if motion is not None:
                d.mocap_pos[:] = motion(state.t_s + dt * k / substeps)
            self.mujoco.mj_step(m, d)
            np.maximum(peak, np.abs(d.qfrc_actuator[self._dofs]), out=peak)
        contacts = robot_obstacle_contacts(self.scene, d)
        return MjPlantState(
            state.t_s + dt, q_des, d.qpos.copy(), d.qvel.copy(), contacts, peak_force=peak
        )

    def observe(self, state: MjPlantState, t_s: float, /) -> ArmObservation:
        """q_des (``observe="reference"``) or the simulated q."""
        if self.observed == "reference":
            return ArmObservation(t_s=t_s, q_rad=state.q_des_rad.copy())
        return ArmObservation(t_s=t_s, q_rad=state.qpos[self.scene.arm.qpos_adr].copy())
