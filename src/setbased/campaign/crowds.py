"""Random unicycle crowds: in the Robotarium arena, and dense crowds in the open plane.

Both build :class:`~setbased.scenarios.unicycle.UnicycleScenario` objects with listed agents
(``[[agents]]``), so a generated run can be written out and rerun with ``setbased run``.

Arena crowds: every agent crosses the arena between two points on opposite sides of the centre,
each on the arena rectangle shrunk by ``margin_m`` (at least 0.15 m) and then by a factor
drawn in [0.5, 1] (so that twelve robots fit), on a straight line or on a
sine about that line (eq. (45)-(46) through :meth:`SinePath.from_heading` parameters, written
as the general eq. (59)-(60)); every sampled point of every path lies at least ``margin_m``
inside the arena edge (checked on 200 points per path); starts are at least
``start_separation_m`` apart from each other, and so are goals.

Open-plane crowds: starts drawn uniformly in a disk whose area gives ``density_per_m2``
agents per square metre, at least ``start_separation_m`` apart; every goal is the start
rotated about the centre by one common angle near pi (so goals keep the starts' separation):
everybody crosses the middle at once.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.scenarios.unicycle import (
    AgentSpec,
    ControllerOverrides,
    SinePathSpec,
    StraightPathSpec,
    UnicycleScenario,
)

__all__ = ["ARENA_X_M", "ARENA_Y_M", "arena_crowd", "open_crowd"]

#: The Robotarium arena [m].
ARENA_X_M = (-1.6, 1.6)
ARENA_Y_M = (-1.0, 1.0)
_TRIES = 400


def _box_point(phi: float, half_x: float, half_y: float) -> tuple[float, float]:
    """Where the ray from the centre at angle ``phi`` meets the box boundary."""
    c, s = math.cos(phi), math.sin(phi)
    t = min(
        half_x / abs(c) if abs(c) > 1e-12 else math.inf,
        half_y / abs(s) if abs(s) > 1e-12 else math.inf,
    )
    return t * c, t * s


def _far_enough(p: tuple[float, float], others: list[tuple[float, float]], sep: float) -> bool:
    return all(math.hypot(p[0] - q[0], p[1] - q[1]) >= sep for q in others)


def _inside(xs: np.ndarray, ys: np.ndarray, margin: float) -> bool:
    return bool(
        np.all(xs >= ARENA_X_M[0] + margin - 1e-12)
        and np.all(xs <= ARENA_X_M[1] - margin + 1e-12)
        and np.all(ys >= ARENA_Y_M[0] + margin - 1e-12)
        and np.all(ys <= ARENA_Y_M[1] - margin + 1e-12)
    )


def _sine_spec(
    start: tuple[float, float], end: tuple[float, float], amp: float, waves: float
) -> SinePathSpec:
    dx, dy = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dx, dy)
    alpha = math.atan2(dy, dx)
    omega = 2.0 * math.pi * waves / length
    return SinePathSpec(
        type="sine",
        amplitude_x_m=-amp * math.sin(alpha),
        omega_x=omega,
        x0_m=start[0],
        a=math.cos(alpha),
        amplitude_y_m=amp * math.cos(alpha),
        omega_y=omega,
        y0_m=start[1],
        b=math.sin(alpha),
        theta_end=length,
    )


def _sine_points(spec: SinePathSpec) -> tuple[np.ndarray, np.ndarray]:
    th = np.linspace(0.0, spec.theta_end, 200)
    xs = spec.amplitude_x_m * np.sin(spec.omega_x * th) + spec.x0_m + spec.a * th
    ys = spec.amplitude_y_m * np.sin(spec.omega_y * th) + spec.y0_m + spec.b * th
    return xs, ys


def arena_crowd(rng: np.random.Generator, p: dict[str, Any], *, name: str) -> UnicycleScenario:
    """A random crowd crossing the Robotarium arena (see the module docstring).

    Args:
        rng: The run's generator.
        p: Drawn parameters: ``agents``, ``preset``, ``velocities``, ``paths`` (``"straight"``,
            ``"sine"`` or ``"mixed"``), ``duration_s``, ``margin_m``, ``start_separation_m``,
            ``sine_amplitude_m``.
        name: Scenario name.

    Raises:
        InvalidParameterError: no placement found for the separation asked for.
    """
    n, margin, sep = int(p["agents"]), float(p["margin_m"]), float(p["start_separation_m"])
    half_x, half_y = ARENA_X_M[1] - margin, ARENA_Y_M[1] - margin
    starts: list[tuple[float, float]] = []
    ends: list[tuple[float, float]] = []
    agents: list[AgentSpec] = []
    for k in range(n):
        for _ in range(_TRIES):
            phi = float(rng.uniform(-math.pi, math.pi))
            inset = float(rng.uniform(0.5, 1.0))
            start = _box_point(phi, inset * half_x, inset * half_y)
            back = phi + math.pi + float(rng.uniform(-0.6, 0.6))
            inset = float(rng.uniform(0.5, 1.0))
            end = _box_point(back, inset * half_x, inset * half_y)
            if _far_enough(start, starts, sep) and _far_enough(end, ends, sep):
                break
        else:
            raise InvalidParameterError(
                "parameters.start_separation_m",
                sep,
                f"could not place agent {k + 1} of {n} this far from the others on the arena edge",
            )
        kind = p["paths"] if p["paths"] != "mixed" else ("straight", "sine")[int(rng.integers(2))]
        path: StraightPathSpec | SinePathSpec
        if kind == "sine":
            amp = float(p["sine_amplitude_m"]) * float(rng.uniform(0.5, 1.0))
            waves = float(rng.uniform(1.0, 2.5))
            length = math.hypot(end[0] - start[0], end[1] - start[1])
            # no reversal: |A omega| (|sin a| + |cos a|) < 1 with a margin
            amp = min(amp, 0.6 * length / (2.0 * math.pi * waves * math.sqrt(2.0)))
            for _ in range(_TRIES):
                spec = _sine_spec(start, end, amp, waves)
                if _inside(*_sine_points(spec), margin):
                    break
                amp *= 0.8
            path = spec
        else:
            path = StraightPathSpec(type="straight", start_m=start, end_m=end)
        starts.append(start)
        ends.append(end)
        agents.append(AgentSpec(path=path))
    return UnicycleScenario(
        platform="unicycle",
        name=name,
        description=f"random arena crowd of {n} agents",
        preset=p["preset"],
        controller=ControllerOverrides(crowd=bool(p.get("crowd", False))),
        velocities=p["velocities"],
        duration_s=float(p["duration_s"]),
        robotarium=True,
        agents=agents,
    )


def open_crowd(rng: np.random.Generator, p: dict[str, Any], *, name: str) -> UnicycleScenario:
    """A dense crowd in the open plane swapping sides through the centre.

    Args:
        rng: The run's generator.
        p: Drawn parameters: ``agents``, ``preset``, ``velocities``, ``duration_s``,
            ``density_per_m2``, ``start_separation_m``.
        name: Scenario name.

    Raises:
        InvalidParameterError: the density leaves no room for the separation.
    """
    n, sep = int(p["agents"]), float(p["start_separation_m"])
    radius = math.sqrt(n / (math.pi * float(p["density_per_m2"])))
    pts = np.empty((n, 2))
    for k in range(n):
        for _ in range(_TRIES):
            r = radius * math.sqrt(float(rng.uniform()))
            phi = float(rng.uniform(-math.pi, math.pi))
            cand = np.array([r * math.cos(phi), r * math.sin(phi)])
            if k == 0 or float(np.min(np.hypot(*(pts[:k] - cand).T))) >= sep:
                break
        else:
            raise InvalidParameterError(
                "parameters.density_per_m2",
                p["density_per_m2"],
                f"no room for agent {k + 1} of {n} at start_separation_m = {sep} m",
            )
        pts[k] = cand
    turn = math.pi + float(rng.uniform(-0.3, 0.3))
    c, s = math.cos(turn), math.sin(turn)
    goals = pts @ np.array([[c, s], [-s, c]])
    agents = [
        AgentSpec(
            path=StraightPathSpec(
                type="straight",
                start_m=(float(a[0]), float(a[1])),
                end_m=(float(g[0]), float(g[1])),
            )
        )
        for a, g in zip(pts, goals)
    ]
    return UnicycleScenario(
        platform="unicycle",
        name=name,
        description=f"dense open-plane crowd of {n} agents",
        preset=p["preset"],
        controller=ControllerOverrides(crowd=bool(p.get("crowd", False))),
        velocities=p["velocities"],
        duration_s=float(p["duration_s"]),
        robotarium=False,
        agents=agents,
    )
