"""mink's differential IK on the same scene, as a contract controller (the peer baseline).

``MinkArmController`` runs ``mink.solve_ik`` (daqp) with a frame task on the end-effector
site (position; orientation too when the scenario gives an axis, at cost 0.5), the model's
configuration limits, velocity limits, and one ``CollisionAvoidanceLimit`` over the same geom
pairs the set-based controller uses (robot geoms vs obstacle geoms, and the self pairs), with
the same safe distances (one limit per distinct safe distance).
Needs ``pip install "setbased[peers]"``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from setbased._validation import FloatArray
from setbased.contract import ArmCommand, ArmObservation
from setbased.errors import SetbasedError
from setbased.scenarios.arm_model import ArmModelScenario
from setbased.sim.arm_model_scene import Scene

__all__ = ["MinkArmController"]


class MinkArmController:
    """mink's weighted QP with hard collision limits, on ArmObservation / ArmCommand.

    Args:
        scene: The scene (model, site, pairs).
        goal_m: Site goal [m], shape (3,).
        dt_s: Control period [s].
        axis: Desired site z axis, or None (position only).
        gain_per_s: The task's closed-loop gain [1/s]; mink's frame-task ``gain`` (the
            fraction of the error removed per step) is ``gain_per_s * dt_s``, so both
            controllers approach the goal at the same nominal rate.
        detection_m: mink's ``collision_detection_distance`` [m].
        damping: mink's Levenberg-Marquardt damping.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        goal_m: FloatArray,
        dt_s: float,
        axis: FloatArray | None = None,
        gain_per_s: float = 1.0,
        detection_m: float = 0.05,
        damping: float = 1e-3,
    ) -> None:
        try:
            import mink
        except ImportError:
            raise SetbasedError(
                "the mink baseline needs mink: pip install 'setbased[peers]'"
            ) from None
        self.mink = mink
        self.scene = scene
        arm = scene.arm
        self.model = arm.model
        self.dt_s = float(dt_s)
        self.damping = float(damping)
        self.configuration = mink.Configuration(self.model)
        orientation_cost = 0.0 if axis is None else 0.5
        self.task = mink.FrameTask(
            scene.site,
            "site",
            position_cost=1.0,
            orientation_cost=orientation_cost,
            gain=min(1.0, float(gain_per_s) * self.dt_s),
        )
        rotation = np.eye(3)
        if axis is not None:
            z = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
            helper = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
            x = np.cross(helper, z)
            x /= np.linalg.norm(x)
            rotation = np.column_stack([x, np.cross(z, x), z])
        self.task.set_target(
            mink.SE3.from_rotation_and_translation(
                mink.SO3.from_matrix(rotation), np.asarray(goal_m, dtype=np.float64)
            )
        )
        self.limits: list[Any] = [mink.ConfigurationLimit(self.model)]
        speeds = {
            name: float(v)
            for name, v in zip(arm.joint_names, arm.speed_limits_rps)
            if np.isfinite(v)
        }
        if speeds:
            self.limits.append(mink.VelocityLimit(self.model, speeds))
        # mink takes one minimum distance per limit: one limit per distinct safe distance
        for safe in sorted({p.safe_distance_m for p in scene.pairs}):
            group = [([p.geom1], [p.geom2]) for p in scene.pairs if p.safe_distance_m == safe]
            self.limits.append(
                mink.CollisionAvoidanceLimit(
                    self.model,
                    geom_pairs=group,
                    minimum_distance_from_collisions=safe,
                    collision_detection_distance=safe + detection_m,
                )
            )
        self._mocap = scene.motion

    @classmethod
    def from_scene(cls, scene: Scene, scenario: ArmModelScenario) -> MinkArmController:
        """The baseline for a scenario (its goal, axis and control period)."""
        axis = None if scenario.task.axis is None else np.array(scenario.task.axis)
        return cls(
            scene,
            goal_m=np.array(scenario.task.goal_m),
            dt_s=scenario.dt_s,
            axis=axis,
            gain_per_s=scenario.task.gain_per_s,
            detection_m=scenario.control.activation_m,
        )

    def reset(self) -> None:
        """mink keeps no memory between steps."""

    def step(self, observation: ArmObservation, /) -> tuple[ArmCommand, None]:
        """One ``solve_ik`` at the observed joints."""
        arm = self.scene.arm
        qpos = arm.qpos(observation.q_rad)
        data = self.configuration.data
        if self._mocap is not None:
            data.mocap_pos[:] = self._mocap(observation.t_s)
        self.configuration.update(qpos)
        velocity = self.mink.solve_ik(
            self.configuration,
            [self.task],
            self.dt_s,
            "daqp",
            damping=self.damping,
            limits=self.limits,
        )
        return ArmCommand(q_dot_radps=np.asarray(velocity)[arm.dof_adr].copy()), None
