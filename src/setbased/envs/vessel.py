"""``VesselEnv``: the vessel's contract as a Gymnasium env (``setbased/Vessel-v0``)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from setbased._validation import FloatArray
from setbased.contract import Assembly, VesselCommand, VesselObservation
from setbased.envs.base import (
    ContractEnv,
    EnvSession,
    missing_build,
    nonnegative,
    open_session,
    revalidate,
)
from setbased.platform import vessel_platform
from setbased.scenarios.limits import LENGTH_LIMIT_M, limit_for
from setbased.scenarios.vessel import VesselScenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["VesselEnv"]

StateT = TypeVar("StateT")
RecT = TypeVar("RecT")


#: Observation bound of every speed [m/s]: a scenario's speeds and current are at most the
#: ``_mps`` limit of the schema (100 m/s), a command at most twice the scenario's speed, and
#: a velocity over ground adds the current: three times that limit holds them all.
SPEED_BOUND_MPS = 3.0 * limit_for("speed_mps", "vessel").max_abs
#: Yaw rate bound [rad/s].
YAW_RATE_BOUND_RADPS = math.pi


def _position_bound_m(duration_s: float) -> float:
    """Observation bound of every position [m]: the schema's largest coordinate (20 000 km)
    plus the farthest a ship at :data:`SPEED_BOUND_MPS` gets in ``duration_s``. (Before, a
    fixed 1e6 m: a scenario in UTM coordinates validated, and its first observation was
    outside the observation space.)"""
    return LENGTH_LIMIT_M["vessel"].max_abs + SPEED_BOUND_MPS * duration_s


class VesselEnv(ContractEnv[VesselScenario, VesselObservation, VesselCommand]):
    """A surface vessel among target ships, from a vessel scenario; one step is ``dt_s``.

    * Observation, shape (8 + 4K,) for K target ships: own pose ``eta`` (north [m], east [m],
      heading [rad] wrapped to [-pi, pi]), body velocity ``nu`` (u, v [m/s], r [rad/s]), the
      targets' positions (north, east per ship) [m], their velocities [m/s], the current
      (north, east) [m/s]: the fields of :class:`~setbased.contract.VesselObservation`.
    * Action, shape (2,): surge reference normalised by ``2 speed_mps`` and heading reference
      normalised by pi (``normalize_actions=False``: m/s and rad), applied as
      :class:`~setbased.contract.VesselCommand` to the speed and heading autopilots.
    * Reward: progress towards the end of the path (the decrease of the distance to it [m]
      over the step) minus ``violation_penalty`` for every target ship and island whose
      safe radius R_s contains the vessel after the step.
    * Terminated: within ``arrival_radius_m`` of the path's end. Truncated: after the
      scenario's steps.
    * Reset: the start moves by U(-start_noise_m, start_noise_m) north and east and the start
      heading by U(-start_noise_deg, start_noise_deg); a start inside a safe radius is
      redrawn.
    """

    schema = VesselScenario
    env_id = "setbased/Vessel-v0"

    def __init__(
        self,
        scenario: VesselScenario | str | Path,
        *,
        build: Callable[
            [VesselScenario], Assembly[object, VesselObservation, VesselCommand, object]
        ]
        | None = None,
        render_mode: str | None = None,
        normalize_actions: bool = True,
        start_noise_m: float = 20.0,
        start_noise_deg: float = 5.0,
        arrival_radius_m: float = 20.0,
        violation_penalty: float = 1.0,
    ) -> None:
        self.start_noise_m = nonnegative("start_noise_m", start_noise_m)
        self.start_noise_deg = nonnegative("start_noise_deg", start_noise_deg)
        self.arrival_radius_m = nonnegative("arrival_radius_m", arrival_radius_m)
        self.violation_penalty = nonnegative("violation_penalty", violation_penalty)
        super().__init__(
            scenario, build=build, render_mode=render_mode, normalize_actions=normalize_actions
        )
        self._path = self.scenario.path.build()
        self._end = np.array(self._path.end_xy, dtype=np.float64)

    def _registry_opener(
        self,
    ) -> Callable[[VesselScenario], EnvSession[VesselObservation, VesselCommand]]:
        build = vessel_platform().build
        if build is None:
            raise missing_build("vessel")
        return lambda scenario: open_session(build(scenario))

    def perturb(self, scenario: VesselScenario, rng: np.random.Generator) -> VesselScenario:
        path = scenario.path.build()
        if scenario.start_m is None:
            x0, y0 = path.point_xy(path.theta_start)
            theta = path.theta_start
        else:
            x0, y0 = scenario.start_m
            theta = path.project(x0, y0)
        heading_deg = (
            scenario.start_heading_deg
            if scenario.start_heading_deg is not None
            else math.degrees(path.gamma_p(theta))
        )
        dx, dy = rng.uniform(-self.start_noise_m, self.start_noise_m, 2)
        dpsi = rng.uniform(-self.start_noise_deg, self.start_noise_deg)
        return revalidate(
            scenario,
            {"start_m": [x0 + dx, y0 + dy], "start_heading_deg": heading_deg + dpsi},
        )

    def encode(self, observation: VesselObservation) -> FloatArray:
        eta = np.array(observation.eta, dtype=np.float64)
        eta[2] = math.remainder(eta[2], 2.0 * math.pi)
        return np.concatenate(
            [
                eta,
                observation.nu,
                np.ravel(observation.target_positions_ne_m),
                np.ravel(observation.target_velocities_ne_mps),
                observation.current_ne_mps,
            ]
        ).astype(np.float64)

    def _observation_bounds(self, observation: VesselObservation) -> tuple[FloatArray, FloatArray]:
        k = observation.target_positions_ne_m.shape[0]
        reach = _position_bound_m(self.scenario.duration_s)
        high = np.concatenate(
            [
                [reach, reach, math.pi],
                [SPEED_BOUND_MPS, SPEED_BOUND_MPS, YAW_RATE_BOUND_RADPS],
                np.full(2 * k, reach),
                np.full(2 * k, SPEED_BOUND_MPS),
                [SPEED_BOUND_MPS, SPEED_BOUND_MPS],
            ]
        )
        return -high, high

    def _command_limits(self, observation: VesselObservation) -> FloatArray:
        return np.array([2.0 * self.scenario.speed_mps, math.pi])

    def _command_from_array(self, values: FloatArray) -> VesselCommand:
        return VesselCommand(surge_mps=float(values[0]), heading_rad=float(values[1]))

    def _array_from_command(self, command: VesselCommand) -> FloatArray:
        return np.array([command.surge_mps, command.heading_rad], dtype=np.float64)

    def distance_to_end_m(self, observation: VesselObservation) -> float:
        """Distance from the vessel to the end of its path [m]."""
        return float(np.hypot(*(observation.eta[:2] - self._end)))

    def violations(self, observation: VesselObservation) -> int:
        """How many target ships and islands have the vessel inside their safe radius."""
        p = observation.eta[:2]
        count = 0
        for target, position in zip(self.scenario.targets, observation.target_positions_ne_m):
            count += bool(np.hypot(*(p - position)) < target.safe_radius_m)
        for island in self.scenario.islands:
            count += bool(np.hypot(*(p - np.asarray(island.center_m))) < island.safe_radius_m)
        return count

    def reward(self, before: VesselObservation, after: VesselObservation) -> float:
        progress = self.distance_to_end_m(before) - self.distance_to_end_m(after)
        return progress - self.violation_penalty * self.violations(after)

    def terminated(self, observation: VesselObservation) -> bool:
        return self.distance_to_end_m(observation) < self.arrival_radius_m

    def draw(self, ax: Axes, observation: VesselObservation) -> None:
        from matplotlib.patches import Circle

        thetas = np.linspace(self._path.theta_start, self._path.theta_end, 200)
        points = np.array([self._path.point_xy(float(t)) for t in thetas])
        ax.plot(points[:, 1], points[:, 0], "--", color="0.6", lw=1)  # east right, north up
        north, east, psi = observation.eta
        ax.plot(east, north, "o", color="tab:blue", ms=5)
        ax.plot([east, east + 50 * math.sin(psi)], [north, north + 50 * math.cos(psi)], "-")
        for target, pos in zip(self.scenario.targets, observation.target_positions_ne_m):
            ax.add_patch(Circle((pos[1], pos[0]), target.safe_radius_m, color="tab:red", alpha=0.3))
        for island in self.scenario.islands:
            c = island.center_m
            ax.add_patch(Circle((c[1], c[0]), island.safe_radius_m, color="tab:brown", alpha=0.4))
        ax.set_aspect("equal")
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
