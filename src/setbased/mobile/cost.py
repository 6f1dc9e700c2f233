"""Algorithm 5: the cost function that picks the active obstacle and lambda (Section 8.3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from setbased.mobile.angles import angle_diff
from setbased.mobile.avoidance import ObstacleState, obstacle_geometry
from setbased.mobile.colregs import contact_angle
from setbased.mobile.records import GuidanceParams, oa_heading

__all__ = ["minimize_cost"]

_INF = math.inf


def minimize_cost(
    *,
    x_m: float,
    y_m: float,
    psi_rad: float,
    sway_mps: float,
    obstacles: Sequence[ObstacleState],
    engaged: Sequence[int],
    params: GuidanceParams,
    surge_mps: float | None = None,
) -> tuple[int, int]:
    """Algorithm 5: choose the active obstacle and lambda among the engaged ones.

    One engaged moving obstacle: pass behind it (``omega > 0 -> lambda = +1``). Otherwise,
    for each engaged obstacle j and each direction, the cost
    ``k1 |wrap(psi - psi_oa_j)| - k2 sum_{i != j} (U cos(phi_i - psi_oa_j - beta) - V_o,i)``
    (line 15; the heading difference is taken as the absolute wrapped angle); the minimum wins.

    Args:
        x_m, y_m, psi_rad, sway_mps: Robot state [m, m, rad, m/s].
        obstacles: All obstacles passed to Algorithm 4.
        engaged: Indices (into ``obstacles``) of the engaged ones, not empty.
        params: Options (``k1``, ``k2``, ``lookahead_oa_m``, ``surge_des_mps``).
        surge_mps: Surge ``u`` [m/s] for ``U = hypot(u, v)`` and ``beta = atan2(v, u)``;
            ``None``: ``params.surge_des_mps`` (as in :func:`~setbased.mobile.algorithm4`).

    Returns:
        ``(active index into obstacles, lambda)``.
    """
    u = params.surge_des_mps if surge_mps is None else surge_mps
    speed, beta = math.hypot(u, sway_mps), math.atan2(sway_mps, u)
    first = obstacles[engaged[0]]
    if len(engaged) == 1 and (first.vx_mps != 0.0 or first.vy_mps != 0.0):  # lines 2-9
        return engaged[0], 1 if contact_angle(x_m, y_m, first) > 0.0 else -1
    geos = {j: obstacle_geometry(x_m, y_m, obstacles[j]) for j in engaged}
    best = (_INF, engaged[0], -1)
    for j in engaged:  # lines 12-16; rows: lambda = -1 (cc) then +1 (c)
        for lam in (-1, 1):
            psi_j = oa_heading(geos[j], lam, speed, beta, params)[0]
            cost = params.k1 * abs(angle_diff(psi_rad, psi_j)) - params.k2 * sum(
                speed * math.cos(geos[i].phi_rad - psi_j - beta) - geos[i].radial_speed_mps
                for i in engaged
                if i != j
            )
            if cost < best[0]:
                best = (cost, j, lam)
    return best[1], best[2]
