"""Turn a validated :class:`UnicycleScenario` into arrays: paths, initial poses, constants.

Everything a run needs is checked here, at the boundary, with the project's exceptions:
N >= 1, R_m > R_s after overrides, u_des within the robot's top speed, valid paths, each
theta0 within its path's [theta_start, theta_end], no two agents starting closer than R_s,
and (for Robotarium scenarios) N within the simulator's limit.

Agents are named 1-based in words, as in the paper ("agent 1" has right of way), and by
their 0-based index in field names (``agents[0]``); generated agents name the generator
field that places them (``generator.radius_m`` or ``generator.spacing_m``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from setbased._validation import FloatArray
from setbased.errors import InvalidParameterError, UnsafeStartError
from setbased.mobile.paths import Path, SinePath, StraightPath
from setbased.scenarios.unicycle import AgentSpec, GeneratorSpec, StraightPathSpec, UnicycleScenario
from setbased.unicycle.kernel import ControllerParams, PathArrays
from setbased.unicycle.presets import PRESETS, Preset

__all__ = [
    "ROBOTARIUM_SIM_MAX_ROBOTS",
    "Setup",
    "agent_pair_words",
    "build",
    "expand_agents",
    "path_arrays",
    "start_field",
]

#: The Robotarium simulator accepts at most 22 robots (the testbed 20, checked on export).
ROBOTARIUM_SIM_MAX_ROBOTS = 22


@dataclass(frozen=True)
class Setup:
    """A scenario ready to simulate.

    Attributes:
        name: Scenario name.
        preset: Robot and controller constants (overrides applied).
        params: Controller constants (with the velocity option).
        angular_velocity_limit: w of the si-to-uni mapping [rad/s].
        paths: The N paths as library objects (for plotting and the per-agent reference).
        path_arrays: The same paths as arrays for the vectorised controller.
        theta0: Initial path parameters, (N,).
        poses0: Initial poses, shape (3, N).
        steps: Number of control steps.
        robotarium: Whether the Robotarium's arena and robot limit apply.
        generator: The generator kind (``"antipodal"``, ``"crossing"``) when the agents are
            generated, else None (listed ``[[agents]]``).
    """

    name: str
    preset: Preset
    params: ControllerParams
    angular_velocity_limit: float
    paths: tuple[Path, ...]
    path_arrays: PathArrays
    theta0: FloatArray
    poses0: FloatArray
    steps: int
    robotarium: bool
    generator: str | None = None

    @property
    def n_agents(self) -> int:
        """N."""
        return len(self.paths)


def _make_path(spec: AgentSpec, index: int) -> Path:
    p = spec.path
    try:
        if isinstance(p, StraightPathSpec):
            return StraightPath(p.start_m, p.end_m)
        return SinePath(
            amplitude_x_m=p.amplitude_x_m,
            omega_x=p.omega_x,
            x0_m=p.x0_m,
            a=p.a,
            amplitude_y_m=p.amplitude_y_m,
            omega_y=p.omega_y,
            y0_m=p.y0_m,
            b=p.b,
            theta_end=p.theta_end,
        )
    except InvalidParameterError as exc:
        field = exc.field if exc.field.startswith("path") else f"path.{exc.field}"
        raise InvalidParameterError(
            f"agents[{index}].{field}", exc.value, f"agent {index + 1}: {exc.problem}"
        ) from None


def path_arrays(paths: tuple[Path, ...]) -> PathArrays:
    """Pack straight and sine paths into the arrays of eq. (59)-(60)."""
    rows = []
    for k, path in enumerate(paths):
        if isinstance(path, StraightPath):
            rows.append((0.0, 0.0, path.x0, path.ux, 0.0, 0.0, path.y0, path.uy, path.theta_end))
        elif isinstance(path, SinePath):
            rows.append(
                (
                    path.ax,
                    path.wx,
                    path.x0,
                    path.a,
                    path.ay,
                    path.wy,
                    path.y0,
                    path.b,
                    path.theta_end,
                )
            )
        else:
            raise InvalidParameterError(f"paths[{k}]", type(path).__name__, "unsupported path")
    cols = np.array(rows, dtype=np.float64).T.copy()
    return PathArrays(*cols)


def _straight(start: tuple[float, float], end: tuple[float, float]) -> AgentSpec:
    return AgentSpec(path=StraightPathSpec(type="straight", start_m=start, end_m=end))


def expand_agents(gen: GeneratorSpec) -> list[AgentSpec]:
    """The agents of a generator (see :class:`GeneratorSpec`)."""
    rot = math.radians(gen.rotation_deg)
    out: list[AgentSpec] = []
    if gen.kind == "antipodal":
        for k in range(gen.agents):
            ang = rot + 2.0 * math.pi * k / gen.agents
            c, s = gen.radius_m * math.cos(ang), gen.radius_m * math.sin(ang)
            out.append(_straight((c, s), (-c, -s)))
        return out
    per_stream = math.ceil(gen.agents / gen.streams)
    lanes = max(1, math.ceil(math.sqrt(per_stream)))
    columns = math.ceil(per_stream / lanes)
    half_width = 0.5 * (lanes - 1) * gen.spacing_m
    step = 2.0 * math.pi / 4
    for k in range(gen.agents):
        stream, q = k % gen.streams, k // gen.streams
        lane, col = q % lanes, q // lanes
        ang = rot + stream * step
        ux, uy = math.cos(ang), math.sin(ang)
        lat = (lane - 0.5 * (lanes - 1)) * gen.spacing_m
        back = half_width + gen.gap_m + col * gen.spacing_m
        ahead = half_width + gen.gap_m + (columns - col) * gen.spacing_m
        start = (-back * ux - lat * uy, -back * uy + lat * ux)
        end = (ahead * ux - lat * uy, ahead * uy + lat * ux)
        out.append(_straight(start, end))
    return out


def _params(scenario: UnicycleScenario) -> tuple[Preset, ControllerParams, float]:
    preset = PRESETS[scenario.preset]
    o = scenario.controller
    base = preset.params
    params = replace(
        base,
        safe_radius_m=base.safe_radius_m if o.safe_radius_m is None else o.safe_radius_m,
        mode_radius_m=base.mode_radius_m if o.mode_radius_m is None else o.mode_radius_m,
        speed_mps=base.speed_mps if o.speed_mps is None else o.speed_mps,
        lookahead_m=base.lookahead_m if o.lookahead_m is None else o.lookahead_m,
        k1=base.k1 if o.k1 is None else o.k1,
        k2=base.k2 if o.k2 is None else o.k2,
        planned=scenario.velocities == "planned",
    )
    if o.crowd is not None:
        params = replace(params, crowd=o.crowd)
    if params.crowd:  # the crowd extension's own R_m and Delta unless overridden
        params = replace(
            params,
            mode_radius_m=preset.crowd_mode_radius_m
            if o.mode_radius_m is None
            else o.mode_radius_m,
            lookahead_m=preset.crowd_lookahead_m if o.lookahead_m is None else o.lookahead_m,
        )
    if scenario.robotarium:
        (x0, x1), (y0, y1) = preset.robot.arena_x_m, preset.robot.arena_y_m
        params = replace(params, arena_m=(x0, x1, y0, y1))
    top = preset.robot.max_linear_speed_mps
    if params.speed_mps > top:
        raise InvalidParameterError(
            "controller.speed_mps",
            params.speed_mps,
            f"exceeds the top speed {top:.3g} m/s of the {preset.robot.name} robot "
            f"(preset = {scenario.preset!r})",
        )
    if not params.mode_radius_m > params.safe_radius_m:
        raise InvalidParameterError(
            "controller.mode_radius_m",
            params.mode_radius_m,
            f"R_m must exceed R_s = safe_radius_m = {params.safe_radius_m}",
        )
    limit = o.angular_velocity_limit_radps or preset.angular_velocity_limit
    return preset, params, float(limit)


def build(scenario: UnicycleScenario) -> Setup:
    """Check ``scenario`` and return its :class:`Setup`.

    Raises:
        InvalidParameterError: N = 0, R_m <= R_s, too many robots, bad paths.
        UnsafeStartError: two agents start closer than R_s.
    """
    agents = expand_agents(scenario.generator) if scenario.generator else list(scenario.agents)
    if not agents:
        raise InvalidParameterError("agents", 0, "at least one agent is needed (N = 0)")
    preset, params, limit = _params(scenario)
    if scenario.robotarium and len(agents) > ROBOTARIUM_SIM_MAX_ROBOTS:
        raise InvalidParameterError(
            "agents",
            len(agents),
            f"the Robotarium simulator allows at most {ROBOTARIUM_SIM_MAX_ROBOTS} robots "
            "(set robotarium = false for a swarm in the open plane)",
        )
    paths = tuple(_make_path(a, k) for k, a in enumerate(agents))
    theta0 = np.array([a.theta0 for a in agents], dtype=np.float64)
    generator = scenario.generator.kind if scenario.generator else None
    poses0 = np.empty((3, len(paths)))
    for k, (path, th) in enumerate(zip(paths, theta0)):
        if not path.theta_start <= th <= path.theta_end:
            raise InvalidParameterError(
                f"agents[{k}].theta0",
                float(th),
                f"agent {k + 1} would start off its path (and possibly outside the arena): "
                f"theta0 must lie in [theta_start, theta_end] = "
                f"[{path.theta_start:g}, {path.theta_end:.4g}]",
            )
        poses0[0, k], poses0[1, k] = path.point_xy(float(th))
        poses0[2, k] = path.gamma_p(float(th))
    _check_start(poses0, theta0, params.safe_radius_m, generator)
    return Setup(
        name=scenario.name,
        preset=preset,
        params=params,
        angular_velocity_limit=limit,
        paths=paths,
        path_arrays=path_arrays(paths),
        theta0=theta0,
        poses0=poses0,
        steps=max(1, round(scenario.duration_s / preset.robot.dt_s)),
        robotarium=scenario.robotarium,
        generator=generator,
    )


def agent_pair_words(j: int, i: int) -> str:
    """``"agents 1 and 2 (agents[0], agents[1])"`` for 0-based indices j < i."""
    return f"agents {j + 1} and {i + 1} (agents[{j}], agents[{i}])"


def start_field(generator: str | None, index: int, theta0: float) -> tuple[str, object, str]:
    """(field, value, hint) naming what sets agent ``index``'s start (0-based).

    Listed agents: ``agents[index].theta0`` and its value; generated agents: ``generator``,
    its kind and the generator field to change.
    """
    if generator == "antipodal":
        return "generator", generator, "increase generator.radius_m or reduce generator.agents"
    if generator is not None:
        return "generator", generator, "increase generator.spacing_m"
    return f"agents[{index}].theta0", theta0, "move the start (theta0) or the path"


def _check_start(
    poses0: FloatArray, theta0: FloatArray, safe_radius_m: float, generator: str | None
) -> None:
    from setbased.unicycle.kernel import neighbour_pairs

    i, j, dist = neighbour_pairs(poses0[0], poses0[1], safe_radius_m)
    close = np.flatnonzero(dist < safe_radius_m)
    if close.size:
        k = int(close[0])
        a, b = int(j[k]), int(i[k])
        field, value, hint = start_field(generator, b, float(theta0[b]))
        raise UnsafeStartError(
            field,
            value,
            f"{agent_pair_words(a, b)} start {dist[k]:.3f} m apart, closer than "
            f"R_s = {safe_radius_m} m; {hint}",
        )
