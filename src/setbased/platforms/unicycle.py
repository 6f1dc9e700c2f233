"""Unicycle (differential-drive) dynamics as the Robotarium simulates them, and robot records.

Everything here is a pure function of arrays for all N robots at once (poses shape (3, N):
rows x [m], y [m], theta [rad]; commands shape (2, N): rows v [m/s], omega [rad/s]), so
the same code serves 4 Robotarium robots and a 10 000-agent swarm.

The model follows the Robotarium simulator (``rps`` 2.1; ``docs/unicycle.md`` lists the
constants): forward Euler at 0.033 s, theta wrapped with atan2, each wheel clipped on its own
to the wheel-speed limit (which changes the arc, not just the speed), and the mapping of a
desired planar velocity to (v, omega) of ``create_si_to_uni_dynamics``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from setbased._validation import FloatArray
from setbased.contract import FleetCommand, FleetObservation

__all__ = [
    "GRITSBOT",
    "GTERNAL",
    "ROBOTS",
    "RobotParams",
    "UnicyclePlant",
    "WheelSpeeds",
    "clip_wheels",
    "integrate",
    "si_to_uni",
    "wheel_speeds",
]


@dataclass(frozen=True)
class RobotParams:
    """Physical constants of one Robotarium robot type.

    Attributes:
        name: Preset name.
        dt_s: Control and integration period [s].
        arena_x_m: (min, max) of the arena along x [m].
        arena_y_m: (min, max) of the arena along y [m].
        diameter_m: Robot body diameter [m].
        wheel_radius_m: Wheel radius [m].
        axle_length_m: Distance between the wheels [m].
        max_wheel_speed_radps: Per-wheel speed limit [rad/s].
        collision_diameter_m: Diameter of the collider circle [m].
        collision_offset_m: Collider centre ahead of the axle centre [m].
        max_robots: Largest number of robots a run may use.
    """

    name: str
    dt_s: float
    arena_x_m: tuple[float, float]
    arena_y_m: tuple[float, float]
    diameter_m: float
    wheel_radius_m: float
    axle_length_m: float
    max_wheel_speed_radps: float
    collision_diameter_m: float
    collision_offset_m: float
    max_robots: int

    @property
    def max_linear_speed_mps(self) -> float:
        """Largest |v| with both wheels at their limit [m/s]."""
        return self.max_wheel_speed_radps * self.wheel_radius_m

    @property
    def max_angular_speed_radps(self) -> float:
        """Largest |omega| (wheels at opposite limits) [rad/s]."""
        return 2.0 * self.max_wheel_speed_radps * self.wheel_radius_m / self.axle_length_m

    @property
    def collision_distance_max_m(self) -> float:
        """Largest axle-centre distance the offset collider can flag (robots facing) [m]."""
        return self.collision_diameter_m + 2.0 * self.collision_offset_m


#: Today's Robotarium robot (GTernal), constants of the simulator version 2.1.
GTERNAL = RobotParams(
    name="gternal",
    dt_s=0.033,
    arena_x_m=(-1.6, 1.6),
    arena_y_m=(-1.0, 1.0),
    diameter_m=0.11,
    wheel_radius_m=0.016,
    axle_length_m=0.11,
    max_wheel_speed_radps=12.5,
    collision_diameter_m=0.135,
    collision_offset_m=0.025,
    max_robots=20,
)

#: The paper's robot (GRITSBot, 2017-2018). Only the diameter (0.08 m), the top speed
#: (0.1 m/s) and the step are documented; the wheel geometry is chosen to give that top
#: speed, the collider is the body circle on the axle centre, and the arena is today's so
#: that the same paths serve both presets.
GRITSBOT = RobotParams(
    name="gritsbot",
    dt_s=0.033,
    arena_x_m=(-1.6, 1.6),
    arena_y_m=(-1.0, 1.0),
    diameter_m=0.08,
    wheel_radius_m=0.01,
    axle_length_m=0.05,
    max_wheel_speed_radps=10.0,
    collision_diameter_m=0.08,
    collision_offset_m=0.0,
    max_robots=20,
)

#: Robot presets by name.
ROBOTS: dict[str, RobotParams] = {GTERNAL.name: GTERNAL, GRITSBOT.name: GRITSBOT}


class WheelSpeeds(NamedTuple):
    """Wheel angular speeds [rad/s], each shape (N,)."""

    left: FloatArray
    right: FloatArray


def si_to_uni(
    dxi: FloatArray,
    poses: FloatArray,
    *,
    linear_velocity_gain: float = 1.0,
    angular_velocity_limit: float = math.pi / 2,
) -> FloatArray:
    """Map desired planar velocities to unicycle commands, as ``create_si_to_uni_dynamics``.

    v = g (d . h), omega = w atan2(d . l, d . h) / (pi / 2), with h = (cos th, sin th) and
    l = (-sin th, cos th); v is negative when the heading error exceeds 90 degrees.

    Args:
        dxi: Desired (x_dot, y_dot) [m/s], shape (2, N).
        poses: Poses, shape (3, N).
        linear_velocity_gain: g [-].
        angular_velocity_limit: w [rad/s] (|omega| <= 2 w).

    Returns:
        (v [m/s], omega [rad/s]), shape (2, N).
    """
    c = np.cos(poses[2])
    s = np.sin(poses[2])
    along = dxi[0] * c + dxi[1] * s
    left = -dxi[0] * s + dxi[1] * c
    out = np.empty((2, dxi.shape[1]))
    out[0] = linear_velocity_gain * along
    out[1] = angular_velocity_limit * np.arctan2(left, along) / (math.pi / 2)
    return out


def wheel_speeds(commands: FloatArray, robot: RobotParams) -> WheelSpeeds:
    """Wheel speeds needed for (v, omega) commands of shape (2, N) [rad/s]."""
    half = 0.5 * robot.axle_length_m * commands[1]
    return WheelSpeeds(
        left=(commands[0] - half) / robot.wheel_radius_m,
        right=(commands[0] + half) / robot.wheel_radius_m,
    )


def clip_wheels(commands: FloatArray, robot: RobotParams) -> FloatArray:
    """Clip each wheel to its limit on its own and return the realised (v, omega), (2, N)."""
    limit = robot.max_wheel_speed_radps
    wheels = wheel_speeds(commands, robot)
    left = np.clip(wheels.left, -limit, limit)
    right = np.clip(wheels.right, -limit, limit)
    out = np.empty_like(commands)
    out[0] = 0.5 * robot.wheel_radius_m * (left + right)
    out[1] = robot.wheel_radius_m * (right - left) / robot.axle_length_m
    return out


def integrate(
    poses: FloatArray, commands: FloatArray, robot: RobotParams, *, dt_s: float | None = None
) -> FloatArray:
    """One forward-Euler step of the unicycle (eq. (27) with sway v = 0), after clipping.

    Args:
        poses: Poses, shape (3, N).
        commands: Requested (v, omega), shape (2, N); wheels are clipped first.
        robot: Robot constants (dt, wheel limit).
        dt_s: Step [s]; None = the robot's ``dt_s`` (the Robotarium's 0.033 s).

    Returns:
        New poses, shape (3, N), theta wrapped to (-pi, pi].
    """
    realised = clip_wheels(commands, robot)
    dt = robot.dt_s if dt_s is None else dt_s
    out = np.empty_like(poses)
    out[0] = poses[0] + realised[0] * np.cos(poses[2]) * dt
    out[1] = poses[1] + realised[0] * np.sin(poses[2]) * dt
    theta = poses[2] + realised[1] * dt
    out[2] = np.arctan2(np.sin(theta), np.cos(theta))
    return out


class UnicyclePlant:
    """The fleet :class:`~setbased.contract.Plant`: N unicycles as the Robotarium integrates them.

    The state is the pose array of shape (N, 3) (rows: robots; columns x [m], y [m], theta
    [rad]), the layout of :class:`~setbased.contract.FleetObservation`. ``step`` clips each
    wheel to its limit on its own (:func:`clip_wheels`) and integrates by forward Euler
    (:func:`integrate`); the commands in :class:`~setbased.contract.FleetCommand` are the
    unclipped ones a Robotarium script sends.

    Args:
        robot: Robot constants (wheel geometry and limit).
    """

    def __init__(self, robot: RobotParams) -> None:
        self.robot = robot

    def step(self, state: FloatArray, command: FleetCommand, dt_s: float, /) -> FloatArray:
        """Poses ``dt_s`` later, shape (N, 3) (``state`` is untouched)."""
        commands = np.stack((command.v_mps, command.omega_radps))
        poses: FloatArray = integrate(state.T, commands, self.robot, dt_s=dt_s).T
        return poses

    def observe(self, state: FloatArray, t_s: float, /) -> FleetObservation:
        """The measured poses (a copy), shape (N, 3)."""
        return FleetObservation(t_s=t_s, poses=np.array(state, dtype=np.float64))
