"""Schema of surface-vessel scenario files (``platform = "vessel"``); see ``docs/vessel.md``.

NED coordinates: ``x`` north, ``y`` east [m]; headings and courses clockwise from north, in
fields ending ``_deg``. A scenario is a general encounter: the own ship's path, model and
speed; any number of islands (stationary circles) and target ships (initial position, course,
speed), each with a safe radius ``R_s`` and a mode-change radius ``R_m > R_s``; an optional
constant current. Checks that need several fields (``R_m > R_s``, the start outside every safe
radius, at most :data:`MAX_STEPS` steps, a current slower than 80 % of ``speed_mps``, targets
slower than 95 % of the own worst-case ground speed ``speed_mps - current.speed_mps`` unless
they overtake from astern with ``R_m`` large enough to evade them) are made here so that
``setbased validate`` finds them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Any, Literal

from pydantic import Field, PositiveFloat, ValidationInfo, field_validator, model_validator

from setbased.mobile.avoidance import ObstacleState
from setbased.mobile.colregs import Situation, classify_bearing
from setbased.mobile.paths import Path, PolylinePath, SinePath, StraightPath
from setbased.platforms.vessel import KinematicVesselParams, course_turning, steady_top_speed_mps
from setbased.scenarios.base import StrictModel
from setbased.vessel.derived import (
    FAST_TARGET_RATIO,
    TurningAbility,
    derive,
    evasion_action_radius_m,
    min_mode_margin_m,
)
from setbased.vessel.land import LandSpec, polygons_from_geojson

__all__ = [
    "MAX_STEPS",
    "MIN_GUNNERUS_SPEED_MPS",
    "CurrentConfig",
    "IslandConfig",
    "KinematicConfig",
    "LandConfig",
    "PolylinePathConfig",
    "SinePathConfig",
    "StraightPathConfig",
    "TargetConfig",
    "TurningConfig",
    "VesselScenario",
    "obstacle_names",
]

Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]

#: Largest number of steps ``duration_s / dt_s`` (the run is preallocated in memory).
MAX_STEPS = 2_000_000
#: A current must be slower than this fraction of ``speed_mps``.
MAX_CURRENT_RATIO = 0.8
#: Targets must be slower than this fraction of the worst-case own ground speed.
MAX_TARGET_RATIO = FAST_TARGET_RATIO
#: Smallest ``side_slip_filter_s`` [s]: with shorter filters the Gunnerus sway/yaw loop
#: oscillates and the built-in encounters enter R_s (measured: 10 s gives 1-2 m, 5 s 5-19 m).
MIN_SIDE_SLIP_FILTER_S = 15.0
#: Slowest own ``speed_mps`` of the Gunnerus model [m/s]: below it random encounters entered
#: R_s with the derived defaults (1.0 m/s: 50 of 60; 1.25 m/s marginal, 3 of 60 with the
#: course values rounded; docs/vessel.md, low speed), where in a full turn the hull slides
#: sideways at 1.8-2.0 m/s.
MIN_GUNNERUS_SPEED_MPS = 1.5
#: ``min_dwell_s`` with ``rules = "colregs"`` [s].
DEFAULT_MIN_DWELL_S = 10.0


class StraightPathConfig(StrictModel):
    """Straight line from ``start_m`` to ``end_m`` (eq. (48) with ``A = 0``)."""

    kind: Literal["straight"]
    start_m: Vec2
    end_m: Vec2

    def build(self) -> Path:
        """The library path."""
        return StraightPath(self.start_m, self.end_m)

    @model_validator(mode="after")
    def _buildable(self) -> StraightPathConfig:
        self.build()
        return self


class SinePathConfig(StrictModel):
    """Sine path: the paper's eq. (45)-(46) (``alpha_rad``, ``amplitude_m``, ``omega_radpm``),
    or with ``general = true`` eq. (59)-(60) (``amplitude_x_m`` ... ``a``, ``b``)."""

    kind: Literal["sine"]
    general: bool = False
    alpha_rad: float = 0.0
    amplitude_m: float = 0.0
    omega_radpm: float = 0.0
    amplitude_x_m: float = 0.0
    amplitude_y_m: float = 0.0
    omega_x_radpm: float = 0.0
    omega_y_radpm: float = 0.0
    a: float = 1.0
    b: float = 0.0
    x0_m: float = 0.0
    y0_m: float = 0.0
    length: PositiveFloat = 5000.0

    def build(self) -> Path:
        """The library path."""
        if self.general:
            return SinePath(
                amplitude_x_m=self.amplitude_x_m,
                amplitude_y_m=self.amplitude_y_m,
                omega_x=self.omega_x_radpm,
                omega_y=self.omega_y_radpm,
                x0_m=self.x0_m,
                y0_m=self.y0_m,
                a=self.a,
                b=self.b,
                theta_end=self.length,
            )
        return SinePath.from_heading(
            alpha_rad=self.alpha_rad,
            amplitude_m=self.amplitude_m,
            omega=self.omega_radpm,
            x0_m=self.x0_m,
            y0_m=self.y0_m,
            length_m=self.length,
        )

    @model_validator(mode="after")
    def _buildable(self) -> SinePathConfig:
        if self.general:
            speed = math.hypot(self.a, self.b)
            wiggle = abs(self.amplitude_x_m * self.omega_x_radpm) + abs(
                self.amplitude_y_m * self.omega_y_radpm
            )
            if speed > 1e-9 and speed <= wiggle:
                raise ValueError(
                    "the sine path reverses: need hypot(a, b) = "
                    f"{speed:.6g} > |amplitude_x_m * omega_x_radpm| + "
                    f"|amplitude_y_m * omega_y_radpm| = {wiggle:.6g}"
                )
        else:  # eq. (45)-(46) as the general form: A_x = -A sin(alpha), A_y = A cos(alpha)
            spread = abs(math.sin(self.alpha_rad)) + abs(math.cos(self.alpha_rad))
            wiggle = abs(self.amplitude_m * self.omega_radpm) * spread
            if wiggle >= 1.0:
                raise ValueError(
                    "the sine path may reverse: need |amplitude_m * omega_radpm| * "
                    "(|sin alpha_rad| + |cos alpha_rad|) < 1 (got "
                    f"|{self.amplitude_m} * {self.omega_radpm}| * {spread:.4g} = {wiggle:.6g})"
                )
        self.build()
        return self


class PolylinePathConfig(StrictModel):
    """Waypoint polyline, ``waypoints_m`` shape (n, 2), at least two distinct points."""

    kind: Literal["polyline"]
    waypoints_m: list[Vec2]

    def build(self) -> Path:
        """The library path."""
        return PolylinePath(self.waypoints_m)

    @model_validator(mode="after")
    def _buildable(self) -> PolylinePathConfig:
        self.build()
        return self


PathConfig = Annotated[
    StraightPathConfig | SinePathConfig | PolylinePathConfig, Field(discriminator="kind")
]


class _Circle(StrictModel):
    name: str = ""
    safe_radius_m: PositiveFloat
    mode_radius_m: PositiveFloat

    @model_validator(mode="after")
    def _radii(self) -> _Circle:
        if self.mode_radius_m <= self.safe_radius_m:
            raise ValueError(
                f"mode_radius_m ({self.mode_radius_m}) must exceed safe_radius_m "
                f"({self.safe_radius_m})"
            )
        return self


class IslandConfig(_Circle):
    """A stationary circular obstacle (e.g. Munkholmen)."""

    center_m: Vec2


class LandConfig(StrictModel):
    """Land as a polygon (extension): ``polygon_m`` (vertices north, east [m]) or ``geojson``
    (a file of Polygon / MultiPolygon features, coordinates ``[east, north]`` in metres; one
    land area per polygon). ``safe_radius_m`` / ``mode_radius_m`` are distances from the
    nearest edge (``R_s`` and ``R_m``)."""

    name: str = ""
    polygon_m: list[Vec2] | None = None
    geojson: str | None = None
    safe_radius_m: PositiveFloat
    mode_radius_m: PositiveFloat

    def rings(self) -> list[list[tuple[float, float]]]:
        """The polygons' exterior rings (north, east) [m]."""
        if self.polygon_m is not None:
            return [[(float(v[0]), float(v[1])) for v in self.polygon_m]]
        assert self.geojson is not None  # checked by the validator
        return polygons_from_geojson(self.geojson)

    def specs(self) -> list[LandSpec]:
        """The controller's land records (one per polygon)."""
        rings = self.rings()
        names = [self.name] if len(rings) == 1 else [f"{self.name}#{i}" for i in range(len(rings))]
        return [
            LandSpec(tuple(r), self.safe_radius_m, self.mode_radius_m, n)
            for r, n in zip(rings, names)
        ]

    @model_validator(mode="after")
    def _one_source(self) -> LandConfig:
        if (self.polygon_m is None) == (self.geojson is None):
            raise ValueError("give exactly one of polygon_m and geojson")
        if self.mode_radius_m <= self.safe_radius_m:
            raise ValueError(
                f"mode_radius_m ({self.mode_radius_m}) must exceed safe_radius_m "
                f"({self.safe_radius_m})"
            )
        self.specs()  # a simple polygon, a readable file
        return self


class TargetConfig(_Circle):
    """A target ship moving at constant course and speed over ground (it does not react)."""

    position_m: Vec2
    course_deg: float = 0.0
    speed_mps: Annotated[float, Field(ge=0.0)] = 0.0


class CurrentConfig(StrictModel):
    """A constant ocean current flowing *towards* ``direction_deg``."""

    speed_mps: Annotated[float, Field(ge=0.0)] = 0.0
    direction_deg: float = 0.0

    @property
    def velocity_ne_mps(self) -> tuple[float, float]:
        """``(v_north, v_east)`` [m/s]."""
        d = math.radians(self.direction_deg)
        return self.speed_mps * math.cos(d), self.speed_mps * math.sin(d)


class KinematicConfig(StrictModel):
    """Parameters of the kinematic vessel (``vessel_model = "kinematic"``)."""

    heading_time_constant_s: PositiveFloat = 10.0
    speed_time_constant_s: PositiveFloat = 20.0
    max_yaw_rate_deg_s: PositiveFloat = 3.0
    max_accel_mps2: PositiveFloat = 0.1

    def build(self) -> KinematicVesselParams:
        """The platform parameter record."""
        return KinematicVesselParams(
            heading_time_constant_s=self.heading_time_constant_s,
            speed_time_constant_s=self.speed_time_constant_s,
            max_yaw_rate_radps=math.radians(self.max_yaw_rate_deg_s),
            max_accel_mps2=self.max_accel_mps2,
        )


class TurningConfig(StrictModel):
    """The own ship's turning ability, given instead of the model's (``turning_ability``):
    for example one measured on a real ship, or the heading autopilot's ``max_yaw_rate_deg_s
    = 6``, ``lag_s = 7.917`` that the Gunnerus defaults were derived from before 2026-12-21.
    The derived look-aheads, the margins validation asks for and the COLREGs rules use it;
    the look-aheads are still checked against the model's own turning radius (a claim of
    much faster turns gives look-aheads that are then refused)."""

    max_yaw_rate_deg_s: Annotated[float, Field(ge=0.05, le=90.0)]
    lag_s: Annotated[float, Field(ge=0.0, le=600.0)]


def obstacle_names(
    islands: Sequence[IslandConfig], targets: Sequence[TargetConfig], land: Sequence[LandSpec]
) -> tuple[str, ...]:
    """The names a vessel result gives its obstacles (columns, metrics): islands, targets,
    then the land polygons (:meth:`LandConfig.specs`, one per polygon); unnamed ones
    ``obstacle-<j>`` and ``land-<i>``."""
    circles = [*islands, *targets]
    return tuple(c.name or f"obstacle-{j}" for j, c in enumerate(circles)) + tuple(
        a.name or f"land-{i}" for i, a in enumerate(land)
    )


def _turning(
    vessel_model: str,
    kinematic: KinematicConfig,
    speed_mps: float,
    given: TurningConfig | None = None,
) -> TurningAbility:
    """The own ship's turning ability at ``speed_mps`` (:meth:`VesselScenario.turning`)."""
    if given is not None:
        return TurningAbility(math.radians(given.max_yaw_rate_deg_s), given.lag_s)
    if vessel_model == "gunnerus":
        return TurningAbility(*course_turning(float(speed_mps)))
    return TurningAbility(
        math.radians(kinematic.max_yaw_rate_deg_s), kinematic.heading_time_constant_s
    )


def _fast_limit(data: dict[str, Any]) -> float | None:
    """95 % of the own worst-case ground speed (None: speed or current invalid, reported as
    their own errors)."""
    speed, current = data.get("speed_mps"), data.get("current")
    if speed is None or current is None:
        return None
    return _evasion_limit_mps(speed, current.speed_mps)


def _evasion_limit_mps(speed_mps: float, current_speed_mps: float) -> float:
    """95 % of the own worst-case ground speed ``speed_mps - current_speed_mps`` [m/s]."""
    return float(MAX_TARGET_RATIO * (speed_mps - current_speed_mps))


def _check_fast_target(
    i: int,
    target: TargetConfig,
    data: dict[str, Any],
    start: tuple[float, float],
    path: Path,
    others: int,
) -> None:
    """A target at or above 95 % of the own worst-case ground speed is accepted only as a ship
    overtaking from astern (the overtaken encounter), under ``rules = "colregs"`` (which evades
    it), as the only obstacle (its evasion looks at no other), and with ``R_m`` at least the
    evasion action radius (extension, ``docs/vessel.md``, "Faster ships"): law (37) cannot
    keep R_s from an obstacle that closes faster, and from a smaller range no heading can.
    ``data``: the fields validated before ``targets``; ``others``: the other islands and
    targets."""
    limit = _fast_limit(data)
    if limit is None or target.speed_mps < limit:
        return
    speed, current = data["speed_mps"], data["current"]
    slowest = speed - current.speed_mps  # worst case: heading straight into the current
    name = f"targets[{i}] ({target.name or 'unnamed'}) at {target.speed_mps:g} m/s"
    ground = (
        f"95 % of the own worst-case ground speed {slowest:g} m/s (speed_mps "
        f"{speed:g} - current.speed_mps {current.speed_mps:g})"
    )
    if data.get("rules") != "colregs":
        raise ValueError(
            f"{name} is not below {ground}: the paper's law (37) cannot keep the safe "
            "radius from a faster ship (rules = 'colregs' evades one overtaking from astern)"
        )
    c = math.radians(target.course_deg)
    heading = data.get("start_heading_deg")
    if heading is not None:
        psi = math.radians(heading)
    else:
        theta = path.project(*start) if data.get("start_m") is not None else path.theta_start
        psi = path.gamma_p(theta)
    obstacle = ObstacleState(
        float(target.position_m[0]),
        float(target.position_m[1]),
        target.speed_mps * math.cos(c),
        target.speed_mps * math.sin(c),
        target.safe_radius_m,
        target.mode_radius_m,
    )
    situation = classify_bearing(
        x_m=start[0], y_m=start[1], psi_rad=psi, speed_mps=speed, obstacle=obstacle
    )
    if situation is not Situation.OVERTAKEN:
        raise ValueError(
            f"{name} is not below {ground} and does not start overtaking the own ship "
            f"from astern ({situation.value} at the start): only an overtaking faster ship "
            "is evaded"
        )
    if others:
        raise ValueError(
            f"{name} is not below {ground} and is evaded only as the only obstacle: its "
            f"evasion does not look at the {others} other island(s) or target(s) (with one or "
            "two slower ships beside it, 5 of 20 random encounters entered R_s)"
        )
    need = evasion_action_radius_m(
        safe_radius_m=target.safe_radius_m,
        speed_mps=slowest,
        target_speed_mps=target.speed_mps,
        turning=_turning(
            data.get("vessel_model", "gunnerus"),
            data.get("kinematic", KinematicConfig()),
            data.get("speed_mps", 4.0),
        ),
    )
    if target.mode_radius_m < need:
        raise ValueError(
            f"targets[{i}].mode_radius_m = {target.mode_radius_m:g} m is below the {need:.0f} m "
            f"from which this ship can still evade a ship at {target.speed_mps:g} m/s "
            "(docs/vessel.md, faster ships)"
        )


class VesselScenario(StrictModel):
    """A surface-vessel scenario (Sections 6-7 of the paper)."""

    platform: Literal["vessel"]
    name: str
    description: str = ""
    controller: Literal["setbased", "none", "vo", "sbmpc"] = "setbased"
    vessel_model: Literal["gunnerus", "kinematic"] = "gunnerus"
    kinematic: KinematicConfig = KinematicConfig()
    turning_ability: TurningConfig | None = None
    speed_mps: PositiveFloat = 4.0
    dt_s: Annotated[float, Field(gt=0.0, le=1.0)] = 0.1
    duration_s: PositiveFloat = 1800.0
    lookahead_pf_m: PositiveFloat | None = None
    lookahead_oa_m: PositiveFloat | None = None
    rules: Literal["paper", "colregs"] = "colregs"
    approach: Literal["paper", "hold-distance"] = "hold-distance"
    min_dwell_s: Annotated[float, Field(ge=0.0)] = DEFAULT_MIN_DWELL_S
    colregs_classifier: Literal["omega", "bearing"] = "omega"
    overlap_handling: Literal["cost", "merge"] = "cost"
    side_slip: Literal["ground", "off"] = "ground"
    side_slip_filter_s: Annotated[float, Field(ge=MIN_SIDE_SLIP_FILTER_S)] = 20.0
    k1: Annotated[float, Field(ge=0.0)] = 0.03
    k2: Annotated[float, Field(ge=0.0)] = 1.0
    start_m: Vec2 | None = None
    start_heading_deg: float | None = None
    path: PathConfig
    current: CurrentConfig = CurrentConfig()
    islands: list[IslandConfig] = []
    targets: list[TargetConfig] = []
    land: list[LandConfig] = []

    @model_validator(mode="before")
    @classmethod
    def _rule_defaults(cls, data: Any) -> Any:
        """Defaults that depend on each other: the COLREGs extension (``rules = "colregs"``,
        ``approach = "hold-distance"``, ``min_dwell_s = 10``) unless ``overlap_handling =
        "merge"`` or ``rules = "paper"`` (then the paper's law, no dwell)."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        merge = data.get("overlap_handling") == "merge"
        data.setdefault("rules", "paper" if merge else "colregs")
        colregs = data["rules"] == "colregs"
        data.setdefault("approach", "hold-distance" if colregs else "paper")
        data.setdefault("min_dwell_s", DEFAULT_MIN_DWELL_S if colregs else 0.0)
        return data

    def turning(self) -> TurningAbility:
        """The own ship's turning ability: ``turning_ability`` if given; else, at
        ``speed_mps``, for the Gunnerus the largest rate
        and the apparent dead time of its course over ground in a 90 deg heading step
        (:func:`~setbased.platforms.vessel.course_turning`; before 2026-12-21 the heading
        autopilot's 6 deg/s and 7.9 s at every speed), for the kinematic model its yaw-rate
        limit and heading time constant."""
        return _turning(self.vessel_model, self.kinematic, self.speed_mps, self.turning_ability)

    def model_turning(self) -> TurningAbility:
        """The model's own turning ability at ``speed_mps`` (``turning_ability`` ignored):
        validation checks the look-aheads against its turning radius."""
        return _turning(self.vessel_model, self.kinematic, self.speed_mps)

    @property
    def lookahead_oa(self) -> float:
        """``Delta_oa`` [m]: the field, or derived from the fastest ground speed and the
        turning ability (extension)."""
        if self.lookahead_oa_m is not None:
            return self.lookahead_oa_m
        return derive(self.speed_mps + self.current.speed_mps, self.turning()).lookahead_oa_m

    @property
    def lookahead_pf(self) -> float:
        """``Delta_pf`` [m]: the field, or derived from the fastest ground speed and the
        turning ability (extension)."""
        if self.lookahead_pf_m is not None:
            return self.lookahead_pf_m
        return derive(self.speed_mps + self.current.speed_mps, self.turning()).lookahead_pf_m

    @property
    def evade_above_mps(self) -> float | None:
        """Target ships at or above this speed are evaded (95 % of the own worst-case ground
        speed; extension, ``docs/vessel.md``, "Faster ships"); None with the paper's rules."""
        if self.rules != "colregs":
            return None
        return _evasion_limit_mps(self.speed_mps, self.current.speed_mps)

    def evades(self, target_speed_mps: float) -> bool:
        """Whether a target ship at ``target_speed_mps`` is evaded as a faster ship."""
        limit = self.evade_above_mps
        return limit is not None and target_speed_mps >= limit

    @model_validator(mode="after")
    def _can_keep_safe_radius(self) -> VesselScenario:
        if self.vessel_model == "gunnerus":
            if self.speed_mps < MIN_GUNNERUS_SPEED_MPS:
                raise ValueError(
                    f"speed_mps = {self.speed_mps!r} m/s: below "
                    f"{MIN_GUNNERUS_SPEED_MPS:g} m/s the Gunnerus model slides sideways in a "
                    "turn about as fast as it moves ahead and the guidance was measured not to "
                    "keep R_s (docs/vessel.md, low speed)"
                )
            top = steady_top_speed_mps()
            if self.speed_mps >= top:
                raise ValueError(
                    f"speed_mps = {self.speed_mps:g} m/s: the Gunnerus model cannot hold it "
                    f"(steady top speed {top:.2f} m/s from its thrust and damping)"
                )
        if self.rules == "colregs" and self.overlap_handling != "cost":
            raise ValueError("rules = 'colregs' needs overlap_handling = 'cost'")
        if self.approach == "hold-distance" and self.rules != "colregs":
            raise ValueError("approach = 'hold-distance' needs rules = 'colregs'")
        turning = self.turning()
        ground = self.speed_mps + self.current.speed_mps  # fastest over ground
        # the radius the model turns on, whatever turning_ability claims
        rho = self.speed_mps / self.model_turning().max_yaw_rate_radps
        if self.lookahead_oa < rho:
            advice = (
                "from a turning_ability faster than the model's: give a slower one"
                if self.lookahead_oa_m is None
                else f"leave it out for the derived {derive(ground, turning)[1]:.0f} m"
            )
            raise ValueError(
                f"lookahead_oa_m = {self.lookahead_oa:g} m is below the turning radius "
                f"U / r_max = {rho:.0f} m: eq. (30) would ask for turns the ship cannot make "
                f"({advice})"
            )
        path = self.path.build()
        x0, y0 = self.start_m if self.start_m is not None else path.point_xy(path.theta_start)
        for i, area in enumerate(self.land):
            for spec in area.specs():
                d = spec.signed_distance_m(x0, y0)
                if d < area.safe_radius_m:
                    raise ValueError(
                        f"the vessel starts {d:.0f} m from land[{i}] ({area.name or 'unnamed'}), "
                        f"inside its safe_radius_m = {area.safe_radius_m:g} m"
                    )
        items: list[Any] = [*self.islands, *self.targets, *self.land]
        for i, item in enumerate(items):
            u_o = item.speed_mps if isinstance(item, TargetConfig) else 0.0
            need = min_mode_margin_m(
                speed_mps=ground,
                target_speed_mps=u_o,
                turning=turning,
                lookahead_oa_m=self.lookahead_oa,
            )
            have = item.mode_radius_m - item.safe_radius_m
            if have < need:
                n_i, n_t = len(self.islands), len(self.targets)
                field = (
                    f"islands[{i}]"
                    if i < n_i
                    else f"targets[{i - n_i}]"
                    if i < n_i + n_t
                    else f"land[{i - n_i - n_t}]"
                )
                raise ValueError(
                    f"{field}.mode_radius_m = {item.mode_radius_m:g} m leaves "
                    f"R_m - R_s = {have:.0f} m, below the {need:.0f} m this ship needs to "
                    f"turn onto R_s = {item.safe_radius_m:g} m (closing at "
                    f"{ground + u_o:.1f} m/s; docs/vessel.md, derived parameters)"
                )
        return self

    @field_validator("lookahead_pf_m")
    @classmethod
    def _pf_above_turning_radius(cls, value: float | None, info: ValidationInfo) -> float | None:
        speed = info.data.get("speed_mps")
        model = info.data.get("vessel_model")
        kinematic = info.data.get("kinematic")
        if value is None or speed is None or model is None or kinematic is None:
            return value  # derived (never below rho), or an earlier field already failed
        turning = _turning(model, kinematic, speed)  # the model's own (turning_ability aside)
        rho = speed / turning.max_yaw_rate_radps
        if value < rho:
            raise ValueError(
                f"{value:g} m is below the turning radius U / r_max = {rho:.0f} m: LOS (28) "
                f"would ask for turns sharper than the ship can make (leave it out for the "
                f"derived value, {derive(speed, turning).lookahead_pf_m:.0f} m without a current)"
            )
        return value

    @field_validator("targets", "land")
    @classmethod
    def _distinct_names(cls, items: list[Any], info: ValidationInfo) -> list[Any]:
        # the result's columns and metrics are named after the obstacles (obstacle_names)
        islands = info.data.get("islands") or []
        if info.field_name == "targets":
            names = obstacle_names(islands, items, ())
        else:
            specs = [spec for area in items for spec in area.specs()]
            names = obstacle_names(islands, info.data.get("targets") or [], specs)
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(
                f"islands, targets and land must have distinct names (they name the result's "
                f"columns), got {', '.join(map(repr, twice))} more than once"
            )
        return items

    @field_validator("duration_s")
    @classmethod
    def _step_count(cls, duration: float, info: ValidationInfo) -> float:
        dt = info.data.get("dt_s")
        if dt is None:  # dt_s itself was invalid; that error is reported
            return duration
        steps = duration / dt
        if not 1.0 <= steps <= MAX_STEPS:
            raise ValueError(
                f"duration_s / dt_s = {duration:g} / {dt:g} = {steps:.6g} steps: must be "
                f"between 1 and {MAX_STEPS} (the run is recorded in memory)"
            )
        return duration

    @field_validator("current")
    @classmethod
    def _current_below_speed(cls, current: CurrentConfig, info: ValidationInfo) -> CurrentConfig:
        speed = info.data.get("speed_mps")
        if speed is not None and current.speed_mps >= MAX_CURRENT_RATIO * speed:
            raise ValueError(
                f"current.speed_mps ({current.speed_mps} m/s) must be below "
                f"{MAX_CURRENT_RATIO:g} x speed_mps ({speed} m/s): the vessel could not keep "
                "its course over ground against it"
            )
        return current

    @field_validator("islands", "targets")
    @classmethod
    def _outside_at_start(cls, items: list[Any], info: ValidationInfo) -> list[Any]:
        path_cfg = info.data.get("path")
        if path_cfg is None:  # the path itself was invalid; that error is reported
            return items
        path = path_cfg.build()
        start = info.data.get("start_m")
        x0, y0 = start if start is not None else path.point_xy(path.theta_start)
        for i, item in enumerate(items):
            cx, cy = item.center_m if isinstance(item, IslandConfig) else item.position_m
            if math.hypot(x0 - cx, y0 - cy) < item.safe_radius_m:
                raise ValueError(
                    f"the vessel starts inside the safe radius of {info.field_name}[{i}] "
                    f"({item.name or 'unnamed'}, R_s = {item.safe_radius_m} m)"
                )
            if isinstance(item, TargetConfig):
                others = len(info.data.get("islands") or []) + len(items) - 1
                _check_fast_target(i, item, info.data, (x0, y0), path, others)
        return items

    @field_validator("land")
    @classmethod
    def _no_land_with_a_faster_ship(cls, land: list[LandConfig], info: ValidationInfo) -> Any:
        limit = _fast_limit(info.data)
        targets = info.data.get("targets") or []
        if land and limit is not None:
            for i, t in enumerate(targets):
                if t.speed_mps >= limit:
                    raise ValueError(
                        f"targets[{i}] ({t.name or 'unnamed'}) is a faster ship, evaded only "
                        "as the only obstacle: its evasion does not look at land"
                    )
        return land
