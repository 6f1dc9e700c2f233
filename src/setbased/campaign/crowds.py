"""Dense unicycle crowds in the open plane for the ``unicycle-open`` campaign family.

Arena crowds come from the library's generator,
:func:`setbased.unicycle.crowds.random_arena_crowd` (the ``unicycle-arena`` family calls it
with the run's generator), so that a campaign and ``docs/scripts/crowds.py`` draw the same
crowds and state the same time limit.

Open-plane crowds: starts drawn uniformly in a disk whose area gives ``density_per_m2``
agents per square metre, at least ``start_separation_m`` apart; every goal is the start
rotated about the centre by one common angle near pi (so goals keep the starts' separation):
everybody crosses the middle at once. The scenario lists its agents (``[[agents]]``), so a
generated run can be written out and rerun with ``setbased run``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.scenarios.unicycle import (
    AgentSpec,
    ControllerOverrides,
    StraightPathSpec,
    UnicycleScenario,
)

__all__ = ["open_crowd"]

_TRIES = 400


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
