"""Schema of model-file arm scenarios (``platform = "arm"`` with a ``[model]`` table).

The robot comes from a model file (MJCF or URDF, a path relative to the scenario file) or a
model the project generates (``name = "ur5"``, ``"arm7"``, ``"panda"``); the obstacles are
listed in ``[[model.obstacles]]`` (sphere, capsule, box, plane, mesh; optionally moving at a
constant velocity) or named among the model's own geoms (``obstacle_geoms``). Units are in
the field names; degrees only in ``_deg`` fields. See ``docs/arm_model.md``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, PositiveFloat, ValidationInfo, field_validator, model_validator

from setbased.scenarios.base import StrictModel

__all__ = [
    "ArmModelScenario",
    "BoxObstacle",
    "CapsuleObstacle",
    "ControlConfig",
    "MeshObstacle",
    "ModelConfig",
    "PlaneObstacle",
    "SphereObstacle",
    "TaskConfig",
    "parse_arm_model",
]

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
NonNegative = Annotated[float, Field(ge=0.0)]


def _nonzero(value: list[float]) -> list[float]:
    if math.sqrt(sum(v * v for v in value)) < 1e-9:
        raise ValueError(f"must have non-zero length, got {value}")
    return value


def _resolve(value: str, info: ValidationInfo) -> str:
    base = (info.context or {}).get("base_dir")
    path = Path(value)
    if not path.is_absolute() and base is not None:
        path = Path(base) / path
    return str(path)


class _Obstacle(StrictModel):
    name: str
    velocity_mps: Vec3 = [0.0, 0.0, 0.0]

    @property
    def moving(self) -> bool:
        """True when the obstacle moves (a mocap body in the model)."""
        return any(v != 0.0 for v in self.velocity_mps)


class SphereObstacle(_Obstacle):
    """A sphere: centre and radius."""

    kind: Literal["sphere"]
    center_m: Vec3
    radius_m: PositiveFloat


class CapsuleObstacle(_Obstacle):
    """A capsule: segment ends and radius (a column is a long capsule)."""

    kind: Literal["capsule"]
    from_m: Vec3
    to_m: Vec3
    radius_m: PositiveFloat

    @model_validator(mode="after")
    def _length(self) -> CapsuleObstacle:
        _nonzero([a - b for a, b in zip(self.to_m, self.from_m)])
        return self


class BoxObstacle(_Obstacle):
    """A box: centre, half sizes and a rotation about the vertical axis."""

    kind: Literal["box"]
    center_m: Vec3
    half_size_m: Annotated[list[PositiveFloat], Field(min_length=3, max_length=3)]
    yaw_deg: float = 0.0


class PlaneObstacle(_Obstacle):
    """A plane (a table top): a point on it and its normal (the free side)."""

    kind: Literal["plane"]
    point_m: Vec3
    normal: Vec3 = [0.0, 0.0, 1.0]

    @field_validator("normal")
    @classmethod
    def _normal(cls, value: list[float]) -> list[float]:
        return _nonzero(value)

    @model_validator(mode="after")
    def _static(self) -> PlaneObstacle:
        if self.moving:
            raise ValueError("a plane cannot move (velocity_mps must be zero)")
        return self


class MeshObstacle(_Obstacle):
    """A mesh: an STL/OBJ file (relative to the scenario) or the vertices of its convex hull."""

    kind: Literal["mesh"]
    center_m: Vec3
    file: str | None = None
    vertices_m: list[Vec3] | None = None
    scale: PositiveFloat = 1.0

    @field_validator("file")
    @classmethod
    def _file(cls, value: str | None, info: ValidationInfo) -> str | None:
        return None if value is None else _resolve(value, info)

    @model_validator(mode="after")
    def _source(self) -> MeshObstacle:
        if (self.file is None) == (self.vertices_m is None):
            raise ValueError("give exactly one of file and vertices_m")
        if self.vertices_m is not None and len(self.vertices_m) < 4:
            raise ValueError("vertices_m needs at least 4 points")
        return self


Obstacle = Annotated[
    SphereObstacle | CapsuleObstacle | BoxObstacle | PlaneObstacle | MeshObstacle,
    Field(discriminator="kind"),
]


class ModelConfig(StrictModel):
    """The robot model, its obstacles and collision pairs, and the plant."""

    name: Literal["ur5", "arm7", "panda"] | None = None
    file: str | None = None
    joints: list[str] | None = None
    ee_site: str | None = None
    ee_body: str | None = None
    start_q_rad: list[float]
    joint_speed_limit_rps: list[PositiveFloat] | None = None
    obstacles: list[Obstacle] = []
    obstacle_geoms: list[str] = []
    safe_distance_m: NonNegative = 0.03
    self_collision: list[Annotated[list[str], Field(min_length=2, max_length=2)]] = []
    self_safe_distance_m: NonNegative = 0.01
    plant: Literal["kinematic", "physics"] = "kinematic"
    actuation: Literal["position", "velocity"] = "position"
    servo_kp: PositiveFloat = 3000.0
    servo_damping_ratio: PositiveFloat = 1.0
    # physics-plant servo extensions (docs/arm_model.md); null / false: the uniform servo_kp
    servo_bandwidth_hz: PositiveFloat | None = 30.0
    servo_feedforward: bool = True
    gravity_compensation: bool = True
    gravity: bool = True

    @field_validator("self_collision")
    @classmethod
    def _distinct_bodies(cls, value: list[list[str]]) -> list[list[str]]:
        for i, (a, b) in enumerate(value):
            if a == b:
                raise ValueError(f"pair {i} pairs body {a!r} with itself")
        return value

    @field_validator("file")
    @classmethod
    def _file(cls, value: str | None, info: ValidationInfo) -> str | None:
        return None if value is None else _resolve(value, info)

    @model_validator(mode="after")
    def _consistent(self) -> ModelConfig:
        if (self.name is None) == (self.file is None):
            raise ValueError("give exactly one of model.name and model.file")
        if (self.ee_site is None) == (self.ee_body is None):
            raise ValueError("give exactly one of model.ee_site and model.ee_body")
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ValueError(f"obstacle names must be unique, got {names}")
        limits = self.joint_speed_limit_rps
        if limits is not None and len(limits) != len(self.start_q_rad):
            raise ValueError(
                f"joint_speed_limit_rps has {len(limits)} entries, start_q_rad has "
                f"{len(self.start_q_rad)}"
            )
        return self


class TaskConfig(StrictModel):
    """The equality level: the end-effector site's position (and optionally its z axis)."""

    goal_m: Vec3
    axis: Vec3 | None = None
    gain_per_s: PositiveFloat = 1.0
    position_tolerance_m: PositiveFloat = 5e-3

    @field_validator("axis")
    @classmethod
    def _axis(cls, value: list[float] | None) -> list[float] | None:
        return None if value is None else _nonzero(value)


class ControlConfig(StrictModel):
    """Options of the set-based controller."""

    damping: NonNegative = 1e-2
    band: PositiveFloat = 2e-3
    pruning: Literal["broad-phase", "none"] = "broad-phase"
    activation_m: PositiveFloat = 0.05
    activation_rad: PositiveFloat = 0.1
    slots: Annotated[int, Field(ge=1, le=64)] = 8
    joint_limit_margin_rad: NonNegative | None = 0.05


class ArmModelScenario(StrictModel):
    """A model-file arm scenario (``platform = "arm"`` plus ``[model]``)."""

    platform: Literal["arm"]
    name: str
    description: str = ""
    controller: Literal["setbased", "mink"] = "setbased"
    duration_s: Annotated[float, Field(gt=0.0, le=3600.0)]
    rate_hz: Annotated[float, Field(gt=0.0, le=10_000.0)] = 125.0
    seed: int = 0
    model: ModelConfig
    task: TaskConfig
    control: ControlConfig = ControlConfig()

    @property
    def dt_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz

    @property
    def steps(self) -> int:
        """Number of control steps."""
        return max(1, round(self.duration_s * self.rate_hz))


def parse_arm_model(data: dict[str, Any], *, base_dir: Path | None) -> ArmModelScenario:
    """Validate a model-file arm scenario; relative file paths are taken from ``base_dir``.

    Raises:
        pydantic.ValidationError: turned into a ScenarioError by the caller.
    """
    return ArmModelScenario.model_validate(
        data, context={"base_dir": None if base_dir is None else str(base_dir)}
    )
