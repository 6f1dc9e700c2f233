"""Scenario schema of the multi-agent unicycle platform (Sections 8-9).

A scenario names a robot-and-controller preset (``"paper"``: GRITSBot with eq. (52)-(55);
``"gternal"``: today's robots, derived constants), optional overrides of the controller
constants, the duration, the obstacle-velocity option and the agents. Agents are either listed
with their paths (``[[agents]]``, index order = priority order, the first has right of way)
or generated (``[generator]``: an antipodal swap on a circle, or streams crossing).

Checks that need the preset (R_m > R_s after overrides, agents starting closer than R_s,
N within the Robotarium's limit) are made when the scenario is built
(:func:`setbased.unicycle.setup.build`), which raises the project's exceptions.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from setbased.platforms.unicycle import GRITSBOT, GTERNAL
from setbased.scenarios.base import StrictModel

__all__ = [
    "AgentSpec",
    "ControllerOverrides",
    "GeneratorSpec",
    "SinePathSpec",
    "StraightPathSpec",
    "UnicycleScenario",
]


class StraightPathSpec(StrictModel):
    """Straight line from ``start_m`` to ``end_m`` (eq. (56)-(58)); the agent stops at the end."""

    type: Literal["straight"]
    start_m: tuple[float, float]
    end_m: tuple[float, float]


class SinePathSpec(StrictModel):
    """The sine path of eq. (59)-(60) for theta in [0, theta_end]."""

    type: Literal["sine"]
    amplitude_x_m: float = 0.0
    omega_x: float = 0.0
    x0_m: float
    a: float
    amplitude_y_m: float = 0.0
    omega_y: float = 0.0
    y0_m: float
    b: float
    theta_end: float = Field(gt=0.0)


PathSpec = Annotated[StraightPathSpec | SinePathSpec, Field(discriminator="type")]


class AgentSpec(StrictModel):
    """One agent: its path and where on it it starts (``theta0``; heading along the path)."""

    path: PathSpec
    theta0: float = Field(default=0.0, ge=0.0)


class GeneratorSpec(StrictModel):
    """Generated agents.

    ``antipodal``: ``agents`` robots evenly on a circle of ``radius_m`` about the origin, each
    driving to the opposite point. ``crossing``: ``streams`` (2: perpendicular, 4: from all
    four sides) blocks of agents on parallel lanes, ``spacing_m`` apart, meeting at the
    origin; agents are numbered round-robin over the streams.
    """

    kind: Literal["antipodal", "crossing"]
    agents: int = Field(ge=1, le=100_000)
    radius_m: float = Field(default=0.8, gt=0.0)
    streams: Literal[2, 4] = 4
    spacing_m: float = Field(default=0.65, gt=0.0)
    gap_m: float = Field(default=0.6, ge=0.0)
    rotation_deg: float = 0.0


#: Controllers of the unicycle platform: the set-based one and the baselines.
ControllerName = Literal["setbased", "barrier", "orca"]


class ControllerOverrides(StrictModel):
    """Which controller runs (``name``) and optional replacements of the preset's constants.

    ``name`` is ``"setbased"`` (default), ``"barrier"`` (the Robotarium's unicycle barrier
    certificates) or ``"orca"`` (ORCA through pyrvo); the baselines live in
    :mod:`setbased.baselines`. A scenario file may also write the name alone at the top
    level, ``controller = "orca"``.

    ``crowd`` switches the crowd extension (the forward speed as a set-based degree of
    freedom, walls of the arena included; ``docs/unicycle.md``) on or off; None = the
    preset's default. ``crowd = false`` is the paper's Algorithms 4-5 exactly.
    """

    name: ControllerName = "setbased"

    safe_radius_m: float | None = Field(default=None, gt=0.0)
    mode_radius_m: float | None = Field(default=None, gt=0.0)
    speed_mps: float | None = Field(default=None, gt=0.0)
    lookahead_m: float | None = Field(default=None, gt=0.0)
    k1: float | None = Field(default=None, ge=0.0)
    k2: float | None = Field(default=None, ge=0.0)
    angular_velocity_limit_radps: float | None = Field(default=None, gt=0.0)
    crowd: bool | None = None


class UnicycleScenario(StrictModel):
    """A multi-agent unicycle scenario (see the module docstring).

    Attributes:
        platform: Always ``"unicycle"``.
        name: Scenario name.
        description: One-line summary (first line) and details.
        preset: ``"paper"`` (GRITSBot, eq. (52)-(55)) or ``"gternal"`` (today's robots).
        controller: Which controller runs and overrides of the preset's constants
            (``controller = "orca"`` at the top level selects a baseline by name).
        velocities: Obstacle velocities used by lower-priority agents: ``"planned"`` (this
            step's plans of the higher-priority agents) or ``"measured"`` (pose differences).
        duration_s: Simulated time [s].
        robotarium: Judge the run against the Robotarium's arena and robot limit; turn off for
            swarms in the open plane.
        agents: Listed agents (priority order).
        generator: Generated agents (instead of ``agents``).
    """

    platform: Literal["unicycle"]
    name: str = Field(min_length=1)
    description: str = ""
    preset: Literal["paper", "gternal"] = "gternal"
    controller: ControllerOverrides = ControllerOverrides()
    velocities: Literal["planned", "measured"] = "planned"
    duration_s: float = Field(gt=0.0, le=36_000.0)
    robotarium: bool = True
    agents: list[AgentSpec] = []
    generator: GeneratorSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _controller_name(cls, data: object) -> object:
        # top-level ``controller = "orca"`` is shorthand for ``[controller] name = "orca"``
        if isinstance(data, dict) and isinstance(data.get("controller"), str):
            return {**data, "controller": {"name": data["controller"]}}
        return data

    @field_validator("duration_s")
    @classmethod
    def _at_least_one_period(cls, duration: float, info: ValidationInfo) -> float:
        # 1e-300 s validated, ran one step and metrics reported the period as the duration
        robot = GRITSBOT if info.data.get("preset") == "paper" else GTERNAL
        if duration < robot.dt_s:
            raise ValueError(
                f"{duration:g} s is shorter than one control period of the {robot.name} "
                f"({robot.dt_s:g} s)"
            )
        return duration

    @property
    def controller_name(self) -> str:
        """The controller that runs: ``"setbased"``, ``"barrier"`` or ``"orca"``."""
        return self.controller.name

    @model_validator(mode="after")
    def _agents_or_generator(self) -> UnicycleScenario:
        if self.generator is None and not self.agents:
            raise ValueError("agents: at least one agent is needed (N = 0), or a [generator]")
        if self.generator is not None and self.agents:
            raise ValueError("agents: give either [[agents]] or [generator], not both")
        return self
