"""The conservative alternative to Algorithm 5: merge overlapping obstacles (Section 8.1).

Engaged obstacles (robot inside ``R_m``) whose mode-change circles overlap are replaced by
one *virtual* obstacle: a circle enclosing all their safe circles, with the largest member
margin ``R_m - R_s`` and the members' mean velocity. Section 8.1 and Fig. 15 show the flaw
this module exists to demonstrate: at the moment of merging the robot may already be inside
the virtual safe radius, and eq. (30), which only sees the virtual obstacle, can then steer it
straight through a real one. The enclosing circle is found with a few Badoiu-Clarkson
iterations (not always minimal; conservative, never too small).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from setbased.mobile.avoidance import ObstacleState

__all__ = ["MergedObstacles", "enclosing_obstacle", "merge_engaged"]


class MergedObstacles(NamedTuple):
    """Result of :func:`merge_engaged`.

    Attributes:
        obstacles: Effective obstacle list (unmerged obstacles, then virtual ones).
        members: For each effective obstacle, the indices of the original obstacles it stands
            for (one index for an unmerged obstacle).
    """

    obstacles: tuple[ObstacleState, ...]
    members: tuple[tuple[int, ...], ...]


def enclosing_obstacle(group: Sequence[ObstacleState], *, iterations: int = 60) -> ObstacleState:
    """A virtual obstacle whose safe circle encloses every member's safe circle.

    Args:
        group: At least one obstacle.
        iterations: Badoiu-Clarkson steps towards the farthest circle.
    """
    cx = sum(o.x_m for o in group) / len(group)
    cy = sum(o.y_m for o in group) / len(group)

    def far(cx: float, cy: float) -> tuple[float, ObstacleState]:
        return max(
            ((math.hypot(o.x_m - cx, o.y_m - cy) + o.safe_radius_m, o) for o in group),
            key=lambda t: t[0],
        )

    for it in range(1, iterations + 1):
        radius, o = far(cx, cy)
        d = math.hypot(o.x_m - cx, o.y_m - cy)
        if d > 0.0:  # move towards the far point of the farthest circle
            px = o.x_m + (o.x_m - cx) / d * o.safe_radius_m
            py = o.y_m + (o.y_m - cy) / d * o.safe_radius_m
            cx += (px - cx) / (it + 1)
            cy += (py - cy) / (it + 1)
    radius = far(cx, cy)[0]
    margin = max(o.mode_radius_m - o.safe_radius_m for o in group)
    vx = sum(o.vx_mps for o in group) / len(group)
    vy = sum(o.vy_mps for o in group) / len(group)
    return ObstacleState(cx, cy, vx, vy, radius, radius + margin)


def merge_engaged(
    x_m: float,
    y_m: float,
    obstacles: Sequence[ObstacleState],
    *,
    sticky: Sequence[tuple[int, ...]] = (),
) -> MergedObstacles:
    """Merge the engaged obstacles whose mode circles overlap into virtual obstacles.

    A merge is latched: a group from the previous step (``sticky``, e.g. the previous
    result's ``members``) stays merged while the robot is inside its virtual mode radius, so
    the virtual obstacle does not flicker when the robot leaves one member's ``R_m``.

    Args:
        x_m, y_m: Robot position [m].
        obstacles: All obstacles.
        sticky: Member groups of the previous step (single-member groups are ignored).

    Returns:
        The effective obstacles (pass them to :func:`~setbased.mobile.algorithm4`) and the
        member indices of each.
    """
    n = len(obstacles)
    engaged = [math.hypot(x_m - o.x_m, y_m - o.y_m) <= o.mode_radius_m for o in obstacles]
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    for group in sticky:
        if len(group) > 1:
            v = enclosing_obstacle([obstacles[i] for i in group])
            if math.hypot(x_m - v.x_m, y_m - v.y_m) <= v.mode_radius_m:
                for i in group[1:]:
                    parent[root(i)] = root(group[0])
    for i in range(n):
        for j in range(i + 1, n):
            if engaged[i] and engaged[j]:
                oi, oj = obstacles[i], obstacles[j]
                if (
                    math.hypot(oi.x_m - oj.x_m, oi.y_m - oj.y_m)
                    < oi.mode_radius_m + oj.mode_radius_m
                ):
                    parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    singles = [g for g in groups.values() if len(g) == 1]
    multis = [g for g in groups.values() if len(g) > 1]
    out = [obstacles[g[0]] for g in singles]
    out += [enclosing_obstacle([obstacles[i] for i in g]) for g in multis]
    return MergedObstacles(tuple(out), tuple(tuple(g) for g in singles + multis))
