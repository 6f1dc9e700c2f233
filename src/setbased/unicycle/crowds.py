"""Seeded random crowds: arena crowds for the Robotarium and dense crowds in the open plane.

Both generators take an explicit :class:`numpy.random.Generator` and return a validated
:class:`~setbased.scenarios.unicycle.UnicycleScenario` together with a flat dict of the drawn
parameters (one campaign-table row: numbers and strings only).

* :func:`random_arena_crowd`: 1-12 agents in the Robotarium arena on crossing straight or sine
  paths (eq. (56)-(60)); starts and goals on a rectangle :data:`START_INSET_M` inside the
  edge, at least :data:`MIN_START_SEPARATION_M` apart (the Robotarium's own positioning), each
  path at least :data:`PATH_INSET_M` inside the edge everywhere. The run lasts
  :func:`arena_time_limit_s`, the stated time limit within which every agent must arrive.
* :func:`dense_open_crowd`: N agents uniformly in a square in the open plane at a density of
  ``neighbours`` other agents within R_m on average, each on a straight path of
  ``path_length_m`` in a random direction (no two starts closer than R_s + 5 cm).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.scenarios.unicycle import (
    AgentSpec,
    ControllerOverrides,
    SinePathSpec,
    StraightPathSpec,
    UnicycleScenario,
)
from setbased.unicycle.presets import PRESETS

__all__ = [
    "MAX_ARENA_AGENTS",
    "MIN_START_SEPARATION_M",
    "PATH_INSET_M",
    "START_INSET_M",
    "CrowdParams",
    "arena_time_limit_s",
    "dense_open_crowd",
    "random_arena_crowd",
]

#: A flat campaign row: parameter name -> number or string.
CrowdParams = dict[str, float | int | str]

#: Starts and goals lie on the rectangle this far inside the arena edge [m].
START_INSET_M = 0.25
#: Every path point stays at least this far inside the arena edge [m] (0.15 m).
PATH_INSET_M = 0.15
#: Starts (and goals) at least this far apart: the Robotarium's positioning reaches them [m].
MIN_START_SEPARATION_M = 0.5
#: Largest arena crowd: starts 0.5 m apart along the 8.4 m rectangle.
MAX_ARENA_AGENTS = 12
#: Arena of the Robotarium (x, y) [m].
_ARENA = ((-1.6, 1.6), (-1.0, 1.0))


def arena_time_limit_s(path_lengths_m: list[float], speed_mps: float, n_agents: int) -> float:
    """The stated time limit of an arena crowd: the longest path at u_des, doubled, plus
    5 s per agent (waiting for the others), rounded up to whole seconds [s]."""
    return float(math.ceil(2.0 * max(path_lengths_m) / speed_mps + 5.0 * n_agents))


def _perimeter_point(s: float, half_x: float, half_y: float) -> tuple[float, float]:
    """The point at arc length ``s`` along the rectangle (+-half_x, +-half_y)."""
    w, h = 2.0 * half_x, 2.0 * half_y
    s = s % (2.0 * (w + h))
    if s < w:
        return (-half_x + s, -half_y)
    s -= w
    if s < h:
        return (half_x, -half_y + s)
    s -= h
    if s < w:
        return (half_x - s, half_y)
    return (-half_x, half_y - (s - w))


def _far(p: tuple[float, float], others: list[tuple[float, float]], d: float) -> bool:
    return all(math.hypot(p[0] - q[0], p[1] - q[1]) >= d for q in others)


def _inside(xs: np.ndarray, ys: np.ndarray, inset: float) -> bool:
    (x0, x1), (y0, y1) = _ARENA
    return bool(
        np.all(xs >= x0 + inset)
        and np.all(xs <= x1 - inset)
        and np.all(ys >= y0 + inset)
        and np.all(ys <= y1 - inset)
    )


def _sine(
    rng: np.random.Generator, start: tuple[float, float], goal: tuple[float, float]
) -> tuple[SinePathSpec, float] | None:
    """A sine wiggle about the segment start-goal that ends at the goal, or None."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    length = math.hypot(dx, dy)
    a, b = dx / length, dy / length
    half_waves = int(rng.integers(1, 5))
    omega = half_waves * math.pi / length
    cap = 0.8 / (omega * (abs(a) + abs(b)))  # the path may not reverse (SinePath's check)
    for amp in (float(rng.uniform(0.05, 0.3)), 0.1, 0.05):
        amp = min(amp, cap)
        ax, ay = -b * amp, a * amp  # along the normal of the segment
        theta = np.linspace(0.0, length, 300)
        xs = ax * np.sin(omega * theta) + start[0] + a * theta
        ys = ay * np.sin(omega * theta) + start[1] + b * theta
        if _inside(xs, ys, PATH_INSET_M):
            speed = np.hypot(
                a + ax * omega * np.cos(omega * theta), b + ay * omega * np.cos(omega * theta)
            )
            spec = SinePathSpec(
                type="sine",
                amplitude_x_m=ax,
                omega_x=omega,
                x0_m=start[0],
                a=a,
                amplitude_y_m=ay,
                omega_y=omega,
                y0_m=start[1],
                b=b,
                theta_end=length,
            )
            return spec, float(np.trapezoid(speed, theta))
    return None


def _separated(points: list[tuple[float, float]]) -> bool:
    return all(_far(p, points[:k], MIN_START_SEPARATION_M) for k, p in enumerate(points))


def _starts_and_goals(
    rng: np.random.Generator, n: int, half_x: float, half_y: float
) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """Starts jittered evenly along the rectangle, goals across it (see the generator)."""
    perimeter = 4.0 * (half_x + half_y)
    spacing = perimeter / n
    for _ in range(2000):
        s0 = float(rng.uniform(0.0, perimeter))
        arcs = s0 + spacing * np.arange(n) + rng.uniform(-0.25, 0.25, n) * spacing
        starts = [_perimeter_point(float(t), half_x, half_y) for t in arcs]
        shift = 0.5 * perimeter + float(rng.uniform(-0.15, 0.15)) * perimeter
        goal_arcs = arcs + shift + rng.uniform(-0.1, 0.1, n) * spacing
        goals_all = [_perimeter_point(float(t), half_x, half_y) for t in goal_arcs]
        if not (_separated(starts) and _separated(goals_all)):
            continue
        perm = np.roll(np.arange(n), int(rng.integers(-(n // 4), n // 4 + 1)))
        for _ in range(2 * n):  # local swaps: who goes where
            k = int(rng.integers(0, max(n - 1, 1)))
            if n > 1:
                trial = perm.copy()
                trial[[k, k + 1]] = trial[[k + 1, k]]
                if _crossing(arcs, goal_arcs[trial], perimeter):
                    perm = trial
        goals = [goals_all[int(m)] for m in perm]
        if _crossing(arcs, goal_arcs[perm], perimeter) and all(
            math.hypot(g[0] - p[0], g[1] - p[1]) >= 1.0 for p, g in zip(starts, goals)
        ):
            return starts, goals
    raise InvalidParameterError("n_agents", n, "no placement with starts and goals 0.5 m apart")


def _crossing(arcs: np.ndarray, goal_arcs: np.ndarray, perimeter: float) -> bool:
    """Every goal lies on the far half of the rectangle (arc distance P/4 .. 3P/4)."""
    d = np.remainder(goal_arcs - arcs, perimeter)
    return bool(np.all((d >= 0.25 * perimeter) & (d <= 0.75 * perimeter)))


def random_arena_crowd(
    rng: np.random.Generator,
    *,
    n_agents: int,
    preset: Literal["paper", "gternal"] = "gternal",
    velocities: Literal["planned", "measured"] = "planned",
    sine_fraction: float = 0.5,
    crowd: bool = True,
) -> tuple[UnicycleScenario, CrowdParams]:
    """A random crowd crossing the Robotarium arena.

    Each agent starts on the rectangle :data:`START_INSET_M` inside the edge and drives to a
    goal on the opposite part of it (arc distance half the perimeter +- a quarter), on a
    straight line or, with probability ``sine_fraction``, a sine wiggle of 1-4 half-waves
    about it. Starts are pairwise at least :data:`MIN_START_SEPARATION_M` apart, and so are
    goals; every path point stays :data:`PATH_INSET_M` inside the edge.

    Args:
        rng: The generator (the only source of randomness).
        n_agents: N, 1 .. :data:`MAX_ARENA_AGENTS`.
        preset: ``"paper"`` (GRITSBot) or ``"gternal"`` (today's robots).
        velocities: Obstacle-velocity option.
        sine_fraction: Probability of a sine path per agent.
        crowd: The crowd extension (default on; False = the paper's Algorithms 4-5).

    Returns:
        The scenario (``duration_s`` = :func:`arena_time_limit_s`) and its flat parameters.

    Raises:
        InvalidParameterError: N outside 1 .. 20, or no placement found.
    """
    if not 1 <= n_agents <= MAX_ARENA_AGENTS:
        raise InvalidParameterError(
            "n_agents",
            n_agents,
            f"must lie in 1 .. {MAX_ARENA_AGENTS} (more do not fit 0.5 m apart on the rectangle)",
        )
    if not 0.0 <= sine_fraction <= 1.0:
        raise InvalidParameterError("sine_fraction", sine_fraction, "must lie in [0, 1]")
    (x0, x1), (y0, y1) = _ARENA
    half_x, half_y = 0.5 * (x1 - x0) - START_INSET_M, 0.5 * (y1 - y0) - START_INSET_M
    starts, goals = _starts_and_goals(rng, n_agents, half_x, half_y)
    agents: list[AgentSpec] = []
    lengths: list[float] = []
    sines = 0
    for start, goal in zip(starts, goals):
        made = _sine(rng, start, goal) if rng.uniform() < sine_fraction else None
        if made is not None:
            spec, length = made
            agents.append(AgentSpec(path=spec))
            sines += 1
        else:
            agents.append(
                AgentSpec(path=StraightPathSpec(type="straight", start_m=start, end_m=goal))
            )
            length = math.hypot(goal[0] - start[0], goal[1] - start[1])
        lengths.append(length)
    speed = PRESETS[preset].params.speed_mps
    limit = arena_time_limit_s(lengths, speed, n_agents)
    scenario = UnicycleScenario(
        platform="unicycle",
        name=f"arena-crowd-{n_agents}",
        description=f"Random arena crowd: {n_agents} agents ({sines} sine paths).",
        preset=preset,
        controller=ControllerOverrides(crowd=crowd),
        velocities=velocities,
        duration_s=limit,
        robotarium=True,
        agents=agents,
    )
    params: CrowdParams = {
        "family": "arena-crowd",
        "n_agents": n_agents,
        "preset": preset,
        "velocities": velocities,
        "sine_paths": sines,
        "path_length_mean_m": float(np.mean(lengths)),
        "path_length_max_m": float(np.max(lengths)),
        "time_limit_s": limit,
    }
    return scenario, params


def dense_open_crowd(
    rng: np.random.Generator,
    *,
    n_agents: int,
    neighbours: float = 3.0,
    path_length_m: float = 3.0,
    preset: Literal["paper", "gternal"] = "gternal",
    velocities: Literal["planned", "measured"] = "measured",
    duration_s: float = 30.0,
    crowd: bool = True,
) -> tuple[UnicycleScenario, CrowdParams]:
    """A dense uniform crowd in the open plane, each agent on a straight line.

    Agents are placed uniformly in a square whose side gives on average ``neighbours`` other
    agents within R_m of each (the worst case of ``setbased bench unicycle-crowd``), no two closer
    than R_s + 0.05 m (rejection of the few that are), each heading in a random direction on a
    straight path of ``path_length_m``.

    Args:
        rng: The generator.
        n_agents: N >= 1.
        neighbours: Mean number of other agents within R_m.
        path_length_m: Length of every path [m].
        preset: Constants.
        velocities: Obstacle-velocity option (measured: one vectorised pass).
        duration_s: Simulated time [s].
        crowd: The crowd extension (default on; False = the paper's Algorithms 4-5).

    Returns:
        The scenario (``robotarium = false``) and its flat parameters.
    """
    if n_agents < 1:
        raise InvalidParameterError("n_agents", n_agents, "must be at least 1")
    if not neighbours > 0.0:
        raise InvalidParameterError("neighbours", neighbours, "must be positive")
    p = PRESETS[preset].params
    side = math.sqrt(n_agents * math.pi * p.mode_radius_m**2 / neighbours)
    gap = p.safe_radius_m + 0.05
    from setbased.unicycle.kernel import neighbour_pairs

    xy = rng.uniform(0.0, side, (2, n_agents))
    for _ in range(200):
        i, _, _ = neighbour_pairs(xy[0], xy[1], gap)
        if i.size == 0:
            break
        bad = np.unique(i)
        xy[:, bad] = rng.uniform(0.0, side, (2, bad.size))
    else:
        raise InvalidParameterError("neighbours", neighbours, "too dense to place the agents")
    heading = rng.uniform(-math.pi, math.pi, n_agents)
    agents = [
        AgentSpec(
            path=StraightPathSpec(
                type="straight",
                start_m=(float(xy[0, k]), float(xy[1, k])),
                end_m=(
                    float(xy[0, k] + path_length_m * math.cos(heading[k])),
                    float(xy[1, k] + path_length_m * math.sin(heading[k])),
                ),
            )
        )
        for k in range(n_agents)
    ]
    scenario = UnicycleScenario(
        platform="unicycle",
        name=f"dense-crowd-{n_agents}",
        description=f"Dense open-plane crowd: {n_agents} agents, {neighbours:g} within R_m.",
        preset=preset,
        controller=ControllerOverrides(crowd=crowd),
        velocities=velocities,
        duration_s=duration_s,
        robotarium=False,
        agents=agents,
    )
    params: CrowdParams = {
        "family": "dense-crowd",
        "n_agents": n_agents,
        "preset": preset,
        "velocities": velocities,
        "neighbours": neighbours,
        "side_m": side,
        "path_length_m": path_length_m,
    }
    return scenario, params
