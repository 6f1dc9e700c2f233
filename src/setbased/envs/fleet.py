"""``FleetEnv``: the unicycle fleet's contract as a Gymnasium env (``setbased/Fleet-v0``)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from setbased._validation import FloatArray
from setbased.contract import Assembly, FleetCommand, FleetObservation
from setbased.envs.base import ContractEnv, EnvSession, missing_build, open_session, revalidate
from setbased.platform import unicycle_platform
from setbased.scenarios.limits import LENGTH_LIMIT_M
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.unicycle.kernel import neighbour_pairs
from setbased.unicycle.setup import build as build_setup

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["FleetEnv"]

StateT = TypeVar("StateT")
RecT = TypeVar("RecT")


#: The schema's largest unicycle coordinate [m] (the observation bound adds the farthest a
#: robot drives in the run).
POSITION_BOUND_M = LENGTH_LIMIT_M["unicycle"].max_abs


class FleetEnv(ContractEnv[UnicycleScenario, FleetObservation, FleetCommand]):
    """N unicycles on their paths, from a unicycle scenario; one step is the robot's ``dt_s``.

    * Observation, shape (N, 3): each robot's pose (x [m], y [m], theta [rad] in [-pi, pi]),
      the ``poses`` of :class:`~setbased.contract.FleetObservation`.
    * Action, shape (N, 2): per robot (v, omega) normalised by the robot's top speed and by
      the larger of its top turn rate and the si-to-uni limit 2 w (``normalize_actions=False``:
      m/s and rad/s), applied as :class:`~setbased.contract.FleetCommand` (the plant clips
      the wheels).
    * Reward: progress of the fleet towards the ends of the paths (the summed decrease of the
      robots' distances to their path ends [m] over the step) minus ``violation_penalty`` for
      every pair closer than R_s after it.
    * Terminated: every robot within ``arrival_radius_m`` of its path's end. Truncated: after
      the scenario's steps.
    * Reset: listed agents start further along their paths by U(0, start_noise_theta) (within
      the path); generated crowds rotate by U(-start_noise_deg, start_noise_deg); a start
      with two robots closer than R_s is redrawn.
    """

    schema = UnicycleScenario
    env_id = "setbased/Fleet-v0"

    def __init__(
        self,
        scenario: UnicycleScenario | str | Path,
        *,
        build: Callable[
            [UnicycleScenario], Assembly[object, FleetObservation, FleetCommand, object]
        ]
        | None = None,
        render_mode: str | None = None,
        normalize_actions: bool = True,
        start_noise_theta: float = 0.05,
        start_noise_deg: float = 5.0,
        arrival_radius_m: float = 0.05,
        violation_penalty: float = 1.0,
    ) -> None:
        self.start_noise_theta = float(start_noise_theta)
        self.start_noise_deg = float(start_noise_deg)
        self.arrival_radius_m = float(arrival_radius_m)
        self.violation_penalty = float(violation_penalty)
        super().__init__(
            scenario, build=build, render_mode=render_mode, normalize_actions=normalize_actions
        )
        self._setup = build_setup(self.scenario)
        self._ends = np.array([p.end_xy for p in self._setup.paths], dtype=np.float64)

    def _registry_opener(
        self,
    ) -> Callable[[UnicycleScenario], EnvSession[FleetObservation, FleetCommand]]:
        build = unicycle_platform().build
        if build is None:
            raise missing_build("unicycle")
        return lambda scenario: open_session(build(scenario))

    def perturb(self, scenario: UnicycleScenario, rng: np.random.Generator) -> UnicycleScenario:
        if scenario.generator is not None:
            generator = scenario.generator.model_dump()
            generator["rotation_deg"] += rng.uniform(-self.start_noise_deg, self.start_noise_deg)
            return revalidate(scenario, {"generator": generator})
        paths = build_setup(scenario).paths
        agents = [a.model_dump() for a in scenario.agents]
        for agent, path in zip(agents, paths):
            moved = agent["theta0"] + rng.uniform(0.0, self.start_noise_theta)
            agent["theta0"] = min(moved, path.theta_end)
        return revalidate(scenario, {"agents": agents})

    def encode(self, observation: FleetObservation) -> FloatArray:
        poses = np.array(observation.poses, dtype=np.float64)
        poses[:, 2] = np.arctan2(np.sin(poses[:, 2]), np.cos(poses[:, 2]))
        return poses

    def _observation_bounds(self, observation: FleetObservation) -> tuple[FloatArray, FloatArray]:
        n = observation.poses.shape[0]
        robot = build_setup(self.scenario).preset.robot
        # the schema's largest coordinate plus the farthest a robot drives in the run (the
        # plant clips its wheels, so its speed is at most the robot's)
        reach = POSITION_BOUND_M + robot.max_linear_speed_mps * self.scenario.duration_s
        high = np.tile([reach, reach, math.pi], (n, 1))
        return -high, high

    def _command_limits(self, observation: FleetObservation) -> FloatArray:
        setup = build_setup(self.scenario)
        robot = setup.preset.robot
        omega = max(robot.max_angular_speed_radps, 2.0 * setup.angular_velocity_limit)
        n = observation.poses.shape[0]
        return np.tile([robot.max_linear_speed_mps, omega], (n, 1))

    def _command_from_array(self, values: FloatArray) -> FleetCommand:
        return FleetCommand(v_mps=values[:, 0].copy(), omega_radps=values[:, 1].copy())

    def _array_from_command(self, command: FleetCommand) -> FloatArray:
        return np.stack([command.v_mps, command.omega_radps], axis=1).astype(np.float64)

    def distances_to_ends_m(self, observation: FleetObservation) -> FloatArray:
        """Each robot's distance to the end of its path [m], shape (N,)."""
        out: FloatArray = np.hypot(*(observation.poses[:, :2] - self._ends).T)
        return out

    def violations(self, observation: FleetObservation) -> int:
        """Pairs of robots closer than R_s."""
        r_s = self._setup.params.safe_radius_m
        _, _, d = neighbour_pairs(observation.poses[:, 0], observation.poses[:, 1], r_s)
        return int(np.count_nonzero(d < r_s))

    def reward(self, before: FleetObservation, after: FleetObservation) -> float:
        progress = float(np.sum(self.distances_to_ends_m(before) - self.distances_to_ends_m(after)))
        return progress - self.violation_penalty * self.violations(after)

    def terminated(self, observation: FleetObservation) -> bool:
        return bool(np.all(self.distances_to_ends_m(observation) < self.arrival_radius_m))

    def draw(self, ax: Axes, observation: FleetObservation) -> None:
        poses = observation.poses
        ax.plot(self._ends[:, 0], self._ends[:, 1], "x", color="tab:green", ms=4)
        ax.quiver(
            poses[:, 0], poses[:, 1], np.cos(poses[:, 2]), np.sin(poses[:, 2]), color="tab:blue"
        )
        ax.set_aspect("equal")
        lo = np.minimum(poses[:, :2].min(axis=0), self._ends.min(axis=0)) - 0.2
        hi = np.maximum(poses[:, :2].max(axis=0), self._ends.max(axis=0)) + 0.2
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
