"""``ArmModelEnv``: a model-file arm's contract as a Gymnasium env (``setbased/ArmModel-v0``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray
from setbased.arm.controller import DEFAULT_SPEED_LIMIT_RPS
from setbased.arm.mjcontrol import MjArmController
from setbased.contract import ArmCommand, ArmObservation, Assembly
from setbased.envs.arm import JointSpaceEnv
from setbased.envs.base import (
    EnvSession,
    missing_build,
    open_session,
)
from setbased.platform import arm_model_platform
from setbased.scenarios.arm_model import ArmModelScenario
from setbased.sim.arm_model import (
    VIOLATION_M,
    SceneProbe,
    build_controller,
    build_scene,
    check_start,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["ArmModelEnv"]

StateT = TypeVar("StateT")
RecT = TypeVar("RecT")

#: ``build(scenario) -> Assembly`` of a model-file arm.
_Build = Callable[[ArmModelScenario], Assembly[StateT, ArmObservation, ArmCommand, RecT]]

#: Half width of the top view [m] (at least; widened to show the goal and the obstacles).
VIEW_HALF_WIDTH_M = 1.0


@dataclass(frozen=True, eq=False)
class _SceneTools:
    """The scenario's scene, measured by the simulator's own probe and start check."""

    probe: SceneProbe
    checker: MjArmController
    parents: NDArray[np.int64]  # body -> parent body
    moving: NDArray[np.bool_]  # the bodies the controlled joints move
    obstacles: NDArray[np.int64]  # obstacle geoms drawn in the top view (not planes)


class ArmModelEnv(JointSpaceEnv[ArmModelScenario]):
    """An arm from a model file (MJCF / URDF through MuJoCo) from an ``ArmModelScenario``,
    kinematic or physics plant; one step is one control period (``1 / rate_hz``).

    * Observation: the joint angles ``q_rad`` of :class:`~setbased.contract.ArmObservation`
      (the joint reference q_des for both plants, as the controller sees it, Fig. 4b), shape
      (n,), bounds +-max(|start| + start_noise_rad + speed limit x duration, the model's joint
      range where limited) rad: what a policy at the speed limit reaches in one episode (the
      plants integrate q_des past a joint's range, so the range alone would not bound it).
    * Action: joint velocities, shape (n,), normalised by the joint speed limits: the
      scenario's ``model.joint_speed_limit_rps``, else the model's (URDF velocity limits, the
      generated arm7's), and pi rad/s (``DEFAULT_SPEED_LIMIT_RPS``, the UR5's) for a joint
      with none (the generated UR5's); ``normalize_actions=False``: in rad/s. Applied as
      :class:`~setbased.contract.ArmCommand`. (The set-based controller is not told the pi
      rad/s fallback: the simulator leaves such a joint unlimited.)
    * Reward: progress of the end-effector site towards ``task.goal_m`` (the decrease of its
      distance [m] over the step) minus ``violation_penalty`` for every collision pair
      (robot-obstacle and self) whose clearance after it is below ``-VIOLATION_M`` (1 mm):
      MuJoCo's distance minus the safe distance, measured as the simulator measures
      ``clearance_m`` (:class:`~setbased.sim.arm_model.SceneProbe`), and counted as its
      ``safe_set_violations``. Both are evaluated at the observed q: for the physics plant
      that is the reference, not the simulated q that lags it.
    * Terminated: the site within ``task.position_tolerance_m`` of the goal. Truncated: after
      the scenario's ``steps``.
    * Reset: every start joint angle moves by U(-start_noise_rad, start_noise_rad); a draw
      that puts a pair closer than its safe distance or a joint outside its limit task's set
      (``UnsafeStartError`` of the simulator's start check, whichever controller ``build``
      makes) is redrawn.
    """

    schema = ArmModelScenario
    env_id = "setbased/ArmModel-v0"
    _start_table = "model"

    def __init__(
        self,
        scenario: ArmModelScenario | str | Path,
        *,
        build: _Build[StateT, RecT] | None = None,
        render_mode: str | None = None,
        normalize_actions: bool = True,
        start_noise_rad: float = 0.05,
        violation_penalty: float = 1.0,
    ) -> None:
        super().__init__(
            scenario,
            build=None if build is None else self._checked(build),
            render_mode=render_mode,
            normalize_actions=normalize_actions,
            start_noise_rad=start_noise_rad,
            violation_penalty=violation_penalty,
        )
        self._goal = np.array(self.scenario.task.goal_m, dtype=np.float64)
        self._tolerance_m = self.scenario.task.position_tolerance_m

    @cached_property
    def _tools(self) -> _SceneTools:
        # built on first use: the base class reads the scenario, then opens the first episode
        scene = build_scene(self.scenario)
        model = scene.arm.model
        plane = int(scene.arm.mujoco.mjtGeom.mjGEOM_PLANE)
        probe = SceneProbe(scene)
        return _SceneTools(
            probe=probe,
            checker=build_controller(self.scenario, scene),
            parents=np.array(model.body_parentid, dtype=np.int64),
            moving=probe.arm.moving_bodies(),
            obstacles=np.array(
                [g for g in scene.obstacle_geoms if int(model.geom_type[g]) != plane],
                dtype=np.int64,
            ),
        )

    def _checked(self, build: _Build[StateT, RecT]) -> _Build[StateT, RecT]:
        """``build`` after the simulator's start check (the model-file ``build`` has none)."""

        def checked(
            scenario: ArmModelScenario,
        ) -> Assembly[StateT, ArmObservation, ArmCommand, RecT]:
            check_start(scenario, self._tools.checker)
            return build(scenario)

        return checked

    def _registry_opener(
        self,
    ) -> Callable[[ArmModelScenario], EnvSession[ArmObservation, ArmCommand]]:
        build = arm_model_platform().build
        if build is None:
            raise missing_build("model-file arm")
        checked = self._checked(build)
        return lambda scenario: open_session(checked(scenario))

    def _observation_bounds(self, observation: ArmObservation) -> tuple[FloatArray, FloatArray]:
        arm = self._tools.probe.arm
        span = np.maximum(np.abs(arm.lower_rad), np.abs(arm.upper_rad))
        bound = np.maximum(self._reach_rad(observation), np.where(np.isfinite(span), span, 0.0))
        return -bound, bound

    def _command_limits(self, observation: ArmObservation) -> FloatArray:
        limits = np.array(self._tools.probe.scene.arm.speed_limits_rps, dtype=np.float64)
        out: FloatArray = np.where(np.isfinite(limits), limits, DEFAULT_SPEED_LIMIT_RPS)
        return out

    def _place(self, observation: ArmObservation) -> SceneProbe:
        probe = self._tools.probe
        probe.place(np.asarray(observation.q_rad, dtype=np.float64), observation.t_s)
        return probe

    def position_error_m(self, observation: ArmObservation) -> float:
        """Distance of the end effector from ``task.goal_m`` [m], reduced as the simulator's
        ``position_error_m``, a norm along an axis (numpy 2.4.6's norm of a single vector
        differed from it in the last bit)."""
        offset = self._place(observation).ee_position_m() - self._goal
        return float(np.linalg.norm(offset[np.newaxis], axis=1)[0])

    def clearances_m(self, observation: ArmObservation) -> FloatArray:
        """Distance minus safe distance of every collision pair [m], shape (P,) (the
        simulator's ``clearance_m`` at the observed q and time)."""
        return self._place(observation).clearances_m()

    def violations(self, observation: ArmObservation) -> int:
        """How many pairs are more than ``VIOLATION_M`` inside their safe distance."""
        return int(np.count_nonzero(self.clearances_m(observation) < -VIOLATION_M))

    def draw(self, ax: Axes, observation: ArmObservation) -> None:
        tools = self._tools
        probe = self._place(observation)
        data, model = probe.arm.data, probe.arm.model
        xy: FloatArray = data.xpos[:, :2]
        half = VIEW_HALF_WIDTH_M
        for g in tools.obstacles.tolist():  # the xy extent of each obstacle's bounding box
            center, size = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = center + corners * size
            world = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
            low, high = world[:, :2].min(axis=0), world[:, :2].max(axis=0)
            ax.fill(
                [low[0], high[0], high[0], low[0]],
                [low[1], low[1], high[1], high[1]],
                color="tab:red",
                alpha=0.3,
                lw=0,
            )
            half = max(half, float(np.max(np.abs(np.r_[low, high]))) * 1.05)
        for body in np.flatnonzero(tools.moving).tolist():  # each moving body to its parent
            parent = int(tools.parents[body])
            ax.plot(*np.c_[xy[parent], xy[body]], "-", color="0.2", lw=2)
        ax.plot(xy[tools.moving, 0], xy[tools.moving, 1], "o", color="0.2", ms=3)
        ee = probe.ee_position_m()
        ax.plot(ee[0], ee[1], "o", color="tab:blue", ms=5)
        ax.plot(*self._goal[:2], "x", color="tab:green", ms=8)
        half = max(half, float(np.max(np.abs(self._goal[:2]))) * 1.05)
        ax.set_aspect("equal")
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
