"""The fleet controller a user runs in a loop of their own: poses in, unicycle velocities out.

:class:`FleetController` implements :class:`setbased.contract.Controller` for N unicycles over
the vectorised kernel (:class:`~setbased.unicycle.kernel.FleetKernel`, Algorithms 4-5,
Section 8) followed by the Robotarium's ``create_si_to_uni_dynamics`` mapping
(:func:`setbased.platforms.unicycle.si_to_uni`)::

    controller = FleetController.from_scenario(load_scenario("robotarium-straight-4"))
    while running:
        command, record = controller.step(FleetObservation(t_s, poses))   # poses (N, 3)
        robot_driver.send(command.v_mps, command.omega_radps)

The simulator (:func:`setbased.sim.unicycle.build`) drives exactly this object, so what a
user runs is what was simulated. The record says "where am I and why" for every agent: the
active obstacle, lambda, the engaged count, the path parameter and cross-track error, the
speed factor of the crowd extension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray, nonnegative_float, positive_float
from setbased.contract import FleetCommand, FleetObservation
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import RobotParams, si_to_uni, wheel_speeds
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.unicycle.kernel import ControllerParams, FleetKernel, PathArrays

__all__ = ["FleetController", "FleetRecord"]

#: Scaled commands aim this fraction of the wheel limit, so that rounding never asks for a
#: wheel speed above it (the Robotarium counts any excess as an actuator warning).
WHEEL_HEADROOM = 1.0 - 1e-9


@dataclass(frozen=True)
class FleetRecord:
    """What the fleet controller decided in one step, per agent (N agents).

    Attributes:
        dxi_mps: Desired planar velocity (x_dot, y_dot) [m/s], shape (2, N) (eq. (50)-(51)).
        psi_des_rad: Desired heading [rad], (N,).
        active: Active obstacle's agent index, or -1 while path following, (N,).
        lam: lambda in {-1, +1}, (N,).
        n_engaged: Number of engaged obstacles, (N,).
        theta: Path parameter, (N,).
        cross_track_m: Cross-track error y_e [m], (N,).
        arrived: Agents that reached the end of their path, (N,).
        speed_factor: Commanded speed over u_des in [0, 1] (1 everywhere unless the crowd
            extension slowed or stopped an agent), (N,).
        sweeps: Fixed-point sweeps of the planned-velocity resolution (1 when measured).
    """

    dxi_mps: FloatArray
    psi_des_rad: FloatArray
    active: NDArray[np.int64]
    lam: FloatArray
    n_engaged: NDArray[np.int64]
    theta: FloatArray
    cross_track_m: FloatArray
    arrived: NDArray[np.bool_]
    speed_factor: FloatArray
    sweeps: int


class FleetController:
    """Set-based path following and collision avoidance for N unicycles (Algorithms 4-5).

    Agent index is priority (agent 0, the paper's agent 1, has right of way).

    Args:
        paths: The N paths (arrays of eq. (56)-(60)).
        params: Guidance constants (a preset's, see :mod:`setbased.unicycle.presets`).
        theta0: Initial path parameters, shape (N,).
        angular_velocity_limit_radps: w of ``create_si_to_uni_dynamics`` [rad/s].
        linear_velocity_gain: g of ``create_si_to_uni_dynamics`` [-].
        robot: The robot; with the crowd extension on, (v, omega) are scaled together so that
            neither wheel exceeds its limit (same arc, no actuator warning; |v| only shrinks,
            which keeps the extension's guarantee). None: sent as ``si_to_uni`` gives them.
    """

    def __init__(
        self,
        paths: PathArrays,
        params: ControllerParams,
        theta0: FloatArray,
        *,
        angular_velocity_limit_radps: float,
        linear_velocity_gain: float = 1.0,
        robot: RobotParams | None = None,
    ) -> None:
        theta = np.asarray(theta0, dtype=np.float64)
        if theta.ndim != 1 or theta.shape[0] != paths.x0.shape[0]:
            raise InvalidParameterError(
                "theta0", theta.shape, f"must have shape ({paths.x0.shape[0]},), one per path"
            )
        _check_params(params)
        self.paths = paths
        self.params = params
        self.theta0 = theta.copy()
        self.angular_velocity_limit_radps = float(angular_velocity_limit_radps)
        self.linear_velocity_gain = float(linear_velocity_gain)
        self.robot = robot
        self.kernel = FleetKernel(paths, params, self.theta0)

    @classmethod
    def from_scenario(cls, scenario: UnicycleScenario) -> FleetController:
        """The controller a validated scenario describes (checked by ``setup.build``)."""
        from setbased.unicycle.setup import build

        s = build(scenario)
        return cls(
            s.path_arrays,
            s.params,
            s.theta0,
            angular_velocity_limit_radps=s.angular_velocity_limit,
            robot=s.preset.robot,
        )

    @property
    def n_agents(self) -> int:
        """N."""
        return int(self.theta0.shape[0])

    def reset(self) -> None:
        """Forget all memory: path parameters back to theta0, latched obstacles and lambdas."""
        self.kernel = FleetKernel(self.paths, self.params, self.theta0)

    def step(self, observation: FleetObservation, /) -> tuple[FleetCommand, FleetRecord]:
        """One control period for all agents.

        Args:
            observation: Measured poses, shape (N, 3): x [m], y [m], theta [rad].

        Returns:
            The unclipped (v, omega) to send (the plant or the robots clip their wheels) and
            the record of the decision.

        Raises:
            InvalidParameterError: the poses do not have shape (N, 3) or are not finite.
        """
        if not isinstance(observation, FleetObservation):
            raise InvalidParameterError(
                "observation", type(observation).__name__, "must be a FleetObservation"
            )
        poses = np.asarray(observation.poses, dtype=np.float64)
        n = self.n_agents
        if poses.shape != (n, 3):
            raise InvalidParameterError(
                "observation.poses", poses.shape, f"must have shape ({n}, 3)"
            )
        if not np.all(np.isfinite(poses)):
            raise InvalidParameterError("observation.poses", "non-finite", "must be finite")
        columns = poses.T
        out = self.kernel.step(columns)
        uni = si_to_uni(
            out.dxi,
            columns,
            linear_velocity_gain=self.linear_velocity_gain,
            angular_velocity_limit=self.angular_velocity_limit_radps,
        )
        if self.robot is not None and self.params.crowd:
            wheels = wheel_speeds(uni, self.robot)
            fastest = np.maximum(np.abs(wheels.left), np.abs(wheels.right))
            limit = self.robot.max_wheel_speed_radps * WHEEL_HEADROOM
            uni = uni * np.minimum(1.0, limit / np.maximum(fastest, 1e-300))
        record = FleetRecord(
            dxi_mps=out.dxi,
            psi_des_rad=out.psi_des,
            active=out.active,
            lam=out.lam,
            n_engaged=out.n_engaged,
            theta=out.theta,
            cross_track_m=out.cross_track,
            arrived=out.arrived,
            speed_factor=out.speed_factor,
            sweeps=out.sweeps,
        )
        return FleetCommand(v_mps=uni[0], omega_radps=uni[1]), record


def _check_params(params: ControllerParams) -> None:
    """A user's own constants (a scenario's are checked by its schema); here, not in
    ``ControllerParams``, because the kernel module is copied into the exported Robotarium
    script, which imports nothing of setbased. Before, ``lookahead_m = 0`` made every
    command NaN without an error."""
    for name in ("safe_radius_m", "mode_radius_m", "speed_mps", "lookahead_m", "dt_s"):
        positive_float(f"params.{name}", getattr(params, name))
    for name in ("k1", "k2", "wall_margin_m"):
        nonnegative_float(f"params.{name}", getattr(params, name))
    if params.mode_radius_m <= params.safe_radius_m:
        raise InvalidParameterError(
            "params.mode_radius_m",
            params.mode_radius_m,
            f"must exceed safe_radius_m = {params.safe_radius_m}",
        )
    if not 0.0 < params.speed_guard < 1.0:
        raise InvalidParameterError("params.speed_guard", params.speed_guard, "must be in (0, 1)")
    if not 0.0 < params.brake_gain <= 1.0:
        raise InvalidParameterError("params.brake_gain", params.brake_gain, "must be in (0, 1]")
