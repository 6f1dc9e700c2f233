"""Algorithms 3-5: when to leave the path, which obstacle to avoid and in which direction.

All three use the paper's single mechanism: the tangent cone of Algorithm 1
(:func:`setbased.core.in_tangent_cone`) applied to ``sigma_a`` (41) with ``C = [R_m, inf)`` and
the distance rate that path following *would* produce,
``U_des cos(phi - psi_pf - beta_des) - V_o`` (Algorithm 3 line 4, eq. (42)).

The functions are pure: the state that Algorithms 3-4 keep between steps (``last_mode``,
lambda, the active obstacle) travels in a :class:`GuidanceMemory` that is passed in and
returned inside the :class:`GuidanceOutput`. ``obstacles`` is an argument, so the multi-agent
priority line of Algorithm 4 ("only higher-priority agents") is just the list the caller passes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from setbased.core.tangent_cone import in_tangent_cone
from setbased.mobile.avoidance import ObstacleGeometry, ObstacleState, obstacle_geometry
from setbased.mobile.colregs import Situation, classify, colregs_lambda
from setbased.mobile.cost import minimize_cost
from setbased.mobile.records import (
    GuidanceMemory,
    GuidanceOutput,
    GuidanceParams,
    Mode,
    oa_heading,
)

__all__ = [
    "GuidanceMemory",
    "GuidanceOutput",
    "GuidanceParams",
    "Mode",
    "algorithm3",
    "algorithm4",
    "minimize_cost",
]

_INF = math.inf


def _speed_beta(
    sway_mps: float, surge_mps: float | None, params: GuidanceParams
) -> tuple[float, float]:
    """``U = hypot(u, v)`` and ``beta = atan2(v, u)``; ``u`` defaults to ``u_des``."""
    u = params.surge_des_mps if surge_mps is None else surge_mps
    return math.hypot(u, sway_mps), math.atan2(sway_mps, u)


def _colregs_choice(
    x_m: float,
    y_m: float,
    psi_rad: float,
    speed: float,
    beta: float,
    obstacle: ObstacleState,
    geo: ObstacleGeometry,
    params: GuidanceParams,
) -> tuple[int, Situation]:
    situation = classify(
        params.classifier, x_m=x_m, y_m=y_m, psi_rad=psi_rad, speed_mps=speed, obstacle=obstacle
    )
    psi_cw = oa_heading(geo, 1, speed, beta, params)[0]
    psi_ccw = oa_heading(geo, -1, speed, beta, params)[0]
    return colregs_lambda(situation, psi_rad, psi_cw, psi_ccw), situation


def _evaluate(
    x_m: float,
    y_m: float,
    psi_pf_rad: float,
    speed: float,
    beta: float,
    obstacles: Sequence[ObstacleState],
) -> tuple[list[ObstacleGeometry], tuple[float, ...], tuple[float, ...], tuple[bool, ...], bool]:
    """Geometry, distances ``sigma_a``, PF distance rates, engaged flags, the verdict ``a``."""
    geos = [obstacle_geometry(x_m, y_m, o) for o in obstacles]
    sigmas: list[float] = []
    rates: list[float] = []
    engaged: list[bool] = []
    ok = True
    cos = math.cos
    for g, o in zip(geos, obstacles):  # one pass (this runs every control step)
        rate = speed * cos(g.phi_rad - psi_pf_rad - beta) - g.radial_speed_mps  # eq. (42), PF
        sigma = g.distance_m
        e = sigma <= o.mode_radius_m
        sigmas.append(sigma)
        rates.append(rate)
        engaged.append(e)
        if e and ok:
            ok = in_tangent_cone(sigma, rate, o.mode_radius_m, _INF)  # Algorithm 1
    return geos, tuple(sigmas), tuple(rates), tuple(engaged), ok


def _path_following(
    psi_pf_rad: float,
    memory: GuidanceMemory,
    sigmas: tuple[float, ...],
    rates: tuple[float, ...],
    engaged: tuple[bool, ...],
) -> GuidanceOutput:
    """Path-following output; lambda and the situation are kept (they re-latch on entry)."""
    mem = GuidanceMemory(Mode.PATH_FOLLOWING, memory.lam, -1, memory.situation)
    return GuidanceOutput(
        psi_pf_rad,
        Mode.PATH_FOLLOWING,
        -1,
        memory.lam,
        memory.situation,
        sigmas,
        rates,
        engaged,
        0.0,
        True,
        mem,
    )


def algorithm3(
    *,
    x_m: float,
    y_m: float,
    psi_rad: float,
    psi_pf_rad: float,
    sway_mps: float,
    obstacle: ObstacleState,
    memory: GuidanceMemory,
    params: GuidanceParams,
    surge_mps: float | None = None,
) -> GuidanceOutput:
    """Algorithm 3: path following or COLREGs avoidance of one obstacle.

    Args:
        x_m, y_m: Position [m].
        psi_rad: Current heading [rad] (for the less-sharp-turn lambda).
        psi_pf_rad: LOS heading of eq. (28) [rad].
        sway_mps: Sway ``v`` [m/s] (0 for unicycles) for ``beta`` and ``U``.
        obstacle: The obstacle.
        memory: Previous step's memory (``GuidanceMemory()`` at start).
        params: Options.
        surge_mps: Surge ``u`` [m/s] used with ``sway_mps`` for ``U = hypot(u, v)`` (38),
            (42) and ``beta = atan2(v, u)`` (30); ``None``: ``params.surge_des_mps``. Give
            ``u`` and ``v`` in the same frame as the obstacle velocities (over ground for a
            vessel in a current, ``docs/vessel.md``).
    """
    speed, beta = _speed_beta(sway_mps, surge_mps, params)
    geos, _, rates, engaged, ok = _evaluate(x_m, y_m, psi_pf_rad, speed, beta, (obstacle,))
    geo = geos[0]
    if ok:  # lines 5-8
        return _path_following(psi_pf_rad, memory, (geo.distance_m,), rates, engaged)
    lam, situation = memory.lam, memory.situation
    if memory.last_mode is Mode.PATH_FOLLOWING:  # lines 10-11: choose and latch lambda
        lam, situation = _colregs_choice(x_m, y_m, psi_rad, speed, beta, obstacle, geo, params)
    psi, k, feasible = oa_heading(geo, lam, speed, beta, params)  # line 12, eq. (30)
    mem = GuidanceMemory(Mode.OBSTACLE_AVOIDANCE, lam, 0, situation)
    return GuidanceOutput(
        psi,
        Mode.OBSTACLE_AVOIDANCE,
        0,
        lam,
        situation,
        (geo.distance_m,),
        rates,
        engaged,
        k,
        feasible,
        mem,
    )


def algorithm4(
    *,
    x_m: float,
    y_m: float,
    psi_rad: float,
    psi_pf_rad: float,
    sway_mps: float,
    obstacles: Sequence[ObstacleState],
    memory: GuidanceMemory,
    params: GuidanceParams,
    surge_mps: float | None = None,
) -> GuidanceOutput:
    """Algorithm 4: several, possibly overlapping obstacles (engaged = inside ``R_m``).

    Path following is kept while the PF rate is in the tangent cone of every engaged
    obstacle (lines 11-17); otherwise :func:`minimize_cost` (or, with
    ``params.single_rule == "colregs"`` and one engaged obstacle, the COLREGs rule) picks the
    active obstacle, and lambda is re-chosen only when the active obstacle changes (line 21).
    Pass only the obstacles this robot must avoid (line 2: higher-priority agents).

    Args: as :func:`algorithm3`, with ``obstacles`` a sequence (may be empty).
    """
    speed, beta = _speed_beta(sway_mps, surge_mps, params)
    geos, sigmas, rates, engaged, ok = _evaluate(x_m, y_m, psi_pf_rad, speed, beta, obstacles)
    if ok:  # lines 15-17
        return _path_following(psi_pf_rad, memory, sigmas, rates, engaged)
    idx = [i for i, e in enumerate(engaged) if e]
    lam, situation = memory.lam, memory.situation
    if params.single_rule == "colregs" and len(idx) == 1:
        active = idx[0]
        if memory.last_mode is Mode.PATH_FOLLOWING or active != memory.active:  # line 21-22
            lam, situation = _colregs_choice(
                x_m, y_m, psi_rad, speed, beta, obstacles[active], geos[active], params
            )
    else:
        active, lam_new = minimize_cost(
            x_m=x_m,
            y_m=y_m,
            psi_rad=psi_rad,
            sway_mps=sway_mps,
            obstacles=obstacles,
            engaged=idx,
            params=params,
            surge_mps=surge_mps,
        )
        if memory.last_mode is Mode.PATH_FOLLOWING or active != memory.active:  # line 21-22
            lam = lam_new
            situation = classify(
                params.classifier,
                x_m=x_m,
                y_m=y_m,
                psi_rad=psi_rad,
                speed_mps=speed,
                obstacle=obstacles[active],
            )
    psi, k, feasible = oa_heading(geos[active], lam, speed, beta, params)  # line 23, eq. (30)
    mem = GuidanceMemory(Mode.OBSTACLE_AVOIDANCE, lam, active, situation)
    return GuidanceOutput(
        psi,
        Mode.OBSTACLE_AVOIDANCE,
        active,
        lam,
        situation,
        sigmas,
        rates,
        engaged,
        k,
        feasible,
        mem,
    )
