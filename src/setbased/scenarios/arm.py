"""Schema of arm scenario files (``platform = "arm"``): robot, equality task, obstacles.

Units are in the field names (``_m``, ``_rad``, ``_s``, ``_hz``, ``_rps``); degrees appear only
in fields ending in ``_deg``. Every vector is checked for finiteness and length, axes for
non-zero length, radii for positivity and DH tables for matching lengths. See ``docs/arm.md``.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Literal

from pydantic import Field, PositiveFloat, ValidationInfo, field_validator, model_validator

from setbased.scenarios.base import StrictModel

__all__ = [
    "ArmScenario",
    "CapsuleObstacle",
    "ColumnObstacle",
    "ControllerConfig",
    "DHTable",
    "JointLimitsConfig",
    "RobotConfig",
    "SphereObstacle",
    "TaskConfig",
]

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]

#: Most control steps a run may have (every series is preallocated).
MAX_STEPS = 1_000_000

#: Names the builder gives its own tasks; an obstacle may not take one.
_BUILTIN_TASK_NAMES = ("position", "fov", "fov-axis", "position+fov", "position+fov-axis")
_JOINT_LIMIT_NAME = re.compile(r"joint-limit-\d+")


def _check_axis(axis: list[float]) -> list[float]:
    if math.sqrt(sum(v * v for v in axis)) < 1e-9:
        raise ValueError(f"must have non-zero length, got {axis}")
    return axis


class DHTable(StrictModel):
    """A custom standard-DH table (all rows the same length n)."""

    a_m: list[float]
    d_m: list[float]
    alpha_deg: list[float]
    offset_deg: list[float] | None = None

    @model_validator(mode="after")
    def _lengths(self) -> DHTable:
        n = len(self.a_m)
        if n < 1:
            raise ValueError("a_m must hold at least one joint")
        for field in ("d_m", "alpha_deg", "offset_deg"):
            row = getattr(self, field)
            if row is not None and len(row) != n:
                raise ValueError(f"{field} has {len(row)} entries but a_m has {n}")
        return self


class RobotConfig(StrictModel):
    """The manipulator: a UR5 preset or a custom DH table, start pose, limits, tracking lag.

    ``joint_speed_limit_rps`` defaults to the UR5's pi rad/s per joint (also for a custom
    chain); ``saturate_joint_speed = false`` turns the saturation off.
    """

    preset: Literal["ur5", "ur5-nominal", "custom"] = "ur5"
    dh: DHTable | None = None
    start_q_rad: list[float]
    joint_speed_limit_rps: list[PositiveFloat] | None = None
    saturate_joint_speed: bool = True
    tracking_time_constant_s: Annotated[float, Field(ge=0.0)] = 0.0

    @model_validator(mode="after")
    def _consistent(self) -> RobotConfig:
        if self.preset == "custom" and self.dh is None:
            raise ValueError("preset 'custom' needs a [robot.dh] table")
        if self.preset != "custom" and self.dh is not None:
            raise ValueError("[robot.dh] is only allowed with preset = 'custom'")
        n = len(self.dh.a_m) if self.dh is not None else 6
        if len(self.start_q_rad) != n:
            raise ValueError(f"start_q_rad has {len(self.start_q_rad)} entries, robot has {n}")
        limits = self.joint_speed_limit_rps
        if limits is not None and len(limits) != n:
            raise ValueError(f"joint_speed_limit_rps has {len(limits)} entries, robot has {n}")
        return self


class TaskConfig(StrictModel):
    """The equality task: position + field of view stacked (Section 4.2, eq. (21)-(23))."""

    goal_m: Vec3
    view_direction: Vec3 = [1.0, 0.0, 0.0]
    gain_per_s: PositiveFloat = 0.4
    fov: Literal["norm", "axis"] = "norm"
    fov_denominator_offset: PositiveFloat = 1e-6
    position_tolerance_m: PositiveFloat = 1e-3
    fov_tolerance: PositiveFloat = 1e-2

    @field_validator("view_direction")
    @classmethod
    def _direction(cls, value: list[float]) -> list[float]:
        return _check_axis(value)


class _ObstacleBase(StrictModel):
    name: str
    radius_m: PositiveFloat
    link: int = -1
    offset_m: Vec3 = [0.0, 0.0, 0.0]

    @field_validator("name")
    @classmethod
    def _not_builtin(cls, value: str) -> str:
        if value in _BUILTIN_TASK_NAMES or _JOINT_LIMIT_NAME.fullmatch(value):
            raise ValueError(f"{value!r} is the name of a built-in task; choose another name")
        return value


class SphereObstacle(_ObstacleBase):
    """Spherical obstacle (eq. (5)-(7))."""

    kind: Literal["sphere"]
    center_m: Vec3


class ColumnObstacle(_ObstacleBase):
    """Infinite column (eq. (8)-(14))."""

    kind: Literal["column"]
    point_m: Vec3
    axis: Vec3

    @field_validator("axis")
    @classmethod
    def _axis(cls, value: list[float]) -> list[float]:
        return _check_axis(value)


class CapsuleObstacle(_ObstacleBase):
    """Capped column with rounded ends: segment from point_m along axis for length_m."""

    kind: Literal["capsule"]
    point_m: Vec3
    axis: Vec3
    length_m: PositiveFloat

    @field_validator("axis")
    @classmethod
    def _axis(cls, value: list[float]) -> list[float]:
        return _check_axis(value)


Obstacle = Annotated[SphereObstacle | ColumnObstacle | CapsuleObstacle, Field(discriminator="kind")]


class JointLimitsConfig(StrictModel):
    """Joint limits as high-priority set-based tasks, one per listed joint (1-based)."""

    joints: list[Annotated[int, Field(ge=1)]]
    lower_deg: list[float]
    upper_deg: list[float]

    @field_validator("joints")
    @classmethod
    def _unique(cls, value: list[int]) -> list[int]:
        if len(set(value)) != len(value):
            raise ValueError(f"each joint may be listed once, got {value}")
        return value

    @model_validator(mode="after")
    def _lengths(self) -> JointLimitsConfig:
        n = len(self.joints)
        if len(self.lower_deg) != n or len(self.upper_deg) != n:
            raise ValueError("joints, lower_deg and upper_deg must have the same length")
        for lo, hi in zip(self.lower_deg, self.upper_deg):
            if not lo < hi:
                raise ValueError(f"lower_deg {lo} must be below upper_deg {hi}")
        return self


class ControllerConfig(StrictModel):
    """Solver options: damping mu, tangent-cone bands, mode order, hold rule, backend.

    ``band_m`` is the band of the obstacle tasks [m], ``band_rad`` that of the joint limits
    [rad]. ``hold``: ``"track"`` (extension: a frozen task tracks its band edge and the drift
    of each step is cancelled) or ``"paper"`` (zero rate, eq. (4)). ``backend``: ``"auto"``
    (the numba kernel whenever it implements the stack), ``"reference"`` (the core TaskStack,
    numpy) or ``"fast"`` (the kernel, or an error). Both give the same numbers to rounding.
    """

    damping: Annotated[float, Field(ge=0.0)] = 1e-2
    band_m: Annotated[float, Field(ge=0.0)] = 5e-3
    band_rad: Annotated[float, Field(ge=0.0)] = 5e-3
    mode_order: Literal["paper", "min-norm"] = "paper"
    hold: Literal["track", "paper"] = "track"
    backend: Literal["reference", "fast", "auto"] = "auto"


class ArmScenario(StrictModel):
    """An arm scenario file (see ``docs/arm.md`` for every field)."""

    platform: Literal["arm"]
    name: str
    description: str = ""
    duration_s: PositiveFloat = 30.0
    rate_hz: PositiveFloat = 125.0
    robot: RobotConfig
    task: TaskConfig
    obstacles: list[Obstacle] = []
    # controller is validated before joint_limits, whose check reads the band. A string
    # selects the controller by name ("setbased" or the baseline "mink"); a table gives the
    # set-based controller's solver options.
    controller: ControllerConfig | Literal["setbased", "mink"] = ControllerConfig()
    joint_limits: JointLimitsConfig | None = None

    @field_validator("controller", mode="before")
    @classmethod
    def _controller_name(cls, value: object) -> object:
        # checked here, not by the union type: its errors name pydantic's internals
        if isinstance(value, dict | ControllerConfig) or value in ("setbased", "mink"):
            return value
        raise ValueError(
            f"must be 'setbased', 'mink' or a [controller] table of the set-based "
            f"solver's options, got {value!r:.60}"
        )

    @field_validator("rate_hz")
    @classmethod
    def _step_count(cls, value: float, info: ValidationInfo) -> float:
        duration = info.data.get("duration_s")
        if duration is not None:
            steps = round(duration * value)
            if not 1 <= steps <= MAX_STEPS:
                raise ValueError(
                    f"duration_s * rate_hz = {duration * value:.6g} steps; a run needs "
                    f"between 1 and {MAX_STEPS} steps"
                )
        return value

    @field_validator("obstacles")
    @classmethod
    def _unique_names(cls, value: list[Obstacle]) -> list[Obstacle]:
        names = [o.name for o in value]
        if len(set(names)) != len(names):
            raise ValueError(f"obstacle names must be unique, got {names}")
        return value

    @field_validator("joint_limits")
    @classmethod
    def _wider_than_band(
        cls, value: JointLimitsConfig | None, info: ValidationInfo
    ) -> JointLimitsConfig | None:
        controller = info.data.get("controller")
        if value is None or controller is None:
            return value
        if isinstance(controller, str):
            controller = ControllerConfig()
        band = controller.band_rad
        for joint, lo, hi in zip(value.joints, value.lower_deg, value.upper_deg):
            if math.radians(hi - lo) <= 2.0 * band:  # TaskStack's rule: the shrunk set is empty
                raise ValueError(
                    f"joint {joint}'s set [{lo}, {hi}] deg must be wider than twice "
                    f"controller.band_rad = {band} rad ({math.degrees(2.0 * band):.3g} deg)"
                )
        return value

    @model_validator(mode="after")
    def _links(self) -> ArmScenario:
        n = len(self.robot.dh.a_m) if self.robot.dh is not None else 6
        for o in self.obstacles:
            if not (o.link == -1 or 0 <= o.link <= n):
                raise ValueError(f"obstacle '{o.name}': link must be -1 or 0..{n}, got {o.link}")
        if self.joint_limits is not None:
            for j in self.joint_limits.joints:
                if j > n:
                    raise ValueError(f"joint_limits.joints: joint {j} > number of joints {n}")
        return self

    @property
    def solver(self) -> ControllerConfig:
        """The set-based controller's options (the defaults when ``controller`` is a name)."""
        ctl = self.controller
        return ctl if isinstance(ctl, ControllerConfig) else ControllerConfig()

    @property
    def controller_name(self) -> str:
        """``"setbased"`` or the baseline's name."""
        return self.controller if isinstance(self.controller, str) else "setbased"

    @property
    def dt_s(self) -> float:
        """Sample time [s]."""
        return 1.0 / self.rate_hz

    @property
    def steps(self) -> int:
        """Number of control steps."""
        return round(self.duration_s * self.rate_hz)
