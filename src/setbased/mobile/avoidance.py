"""The collision-avoidance guidance law, eqs. (30)-(42): track the safe radius about an obstacle.

Obstacle geometry (Fig. 8), with the robot at ``p = (x, y)`` and the obstacle at ``p_o``:

* ``U_o = |p_o_dot|`` (31), ``phi = atan2(y - y_o, x - x_o)`` (32, bearing obstacle -> robot),
* ``beta_o = atan2(y_o_dot, x_o_dot)`` (33), ``V_o = U_o cos(phi - beta_o)`` (34) (> 0: the
  obstacle closes in), ``e = R_s - |p - p_o|`` (35).

The avoidance heading is ``psi_oa = phi + lambda (pi/2 - atan((e + k) / Delta)) - beta_des``
(30); ``lambda = +1`` circles the obstacle with increasing phi (clockwise in NED),
``lambda = -1`` the other way. ``k`` (36)-(40) makes the extra radial speed equal ``V_o``:
``U k / sqrt(Delta^2 + (e + k)^2) = V_o``. The distance rate is eq. (42),
``sigma_dot = U cos(phi - psi - beta) - V_o``.

Per-step records are NamedTuples (immutable, cheap to build in a 10 Hz loop).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from setbased._validation import finite_float, positive_float
from setbased.errors import InfeasibleError, InvalidParameterError

__all__ = [
    "KTerm",
    "ObstacleGeometry",
    "ObstacleState",
    "avoidance_heading",
    "distance_rate",
    "k_term",
    "k_term_saturated",
    "make_obstacle",
    "obstacle_geometry",
]

#: When |V_o| >= U (no real k), :func:`k_term_saturated` uses |V_o| = this fraction of U.
INFEASIBLE_RATIO = 0.99


class ObstacleState(NamedTuple):
    """One obstacle at one instant (a circle moving at constant velocity or standing still).

    Attributes:
        x_m, y_m: Centre [m].
        vx_mps, vy_mps: Velocity [m/s], in the frame of the robot's ``(u, v)`` given to the
            algorithms (over ground in the vessel loop, also under a current).
        safe_radius_m: ``R_s`` > 0 [m], the valid set is ``sigma_a >= R_s`` (41).
        mode_radius_m: ``R_m`` > ``R_s`` [m], where avoidance may switch on (Algorithm 3).
    """

    x_m: float
    y_m: float
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    safe_radius_m: float = 1.0
    mode_radius_m: float = 2.0


def make_obstacle(
    x_m: float,
    y_m: float,
    *,
    vx_mps: float = 0.0,
    vy_mps: float = 0.0,
    safe_radius_m: float,
    mode_radius_m: float,
    field: str = "obstacle",
) -> ObstacleState:
    """Validated :class:`ObstacleState` (finite values, ``0 < R_s < R_m``).

    Raises:
        InvalidParameterError: naming ``field`` and the offending value.
    """
    r_s = positive_float(f"{field}.safe_radius_m", safe_radius_m)
    r_m = positive_float(f"{field}.mode_radius_m", mode_radius_m)
    if r_m <= r_s:
        raise InvalidParameterError(
            f"{field}.mode_radius_m", r_m, f"must exceed safe_radius_m = {r_s}"
        )
    return ObstacleState(
        finite_float(f"{field}.x_m", x_m),
        finite_float(f"{field}.y_m", y_m),
        finite_float(f"{field}.vx_mps", vx_mps),
        finite_float(f"{field}.vy_mps", vy_mps),
        r_s,
        r_m,
    )


class ObstacleGeometry(NamedTuple):
    """Eqs. (31)-(35) and (41) for one robot-obstacle pair.

    Attributes:
        distance_m: ``sigma_a = |p - p_o|`` [m] (41).
        phi_rad: Bearing from obstacle to robot ``phi`` [rad] (32).
        speed_mps: Obstacle speed ``U_o`` [m/s] (31).
        course_rad: Obstacle course ``beta_o`` [rad] (33); 0 when stationary.
        radial_speed_mps: ``V_o`` [m/s] (34), positive when the obstacle closes in.
        e_m: Cross-track error of the safe circle ``e = R_s - sigma_a`` [m] (35).
    """

    distance_m: float
    phi_rad: float
    speed_mps: float
    course_rad: float
    radial_speed_mps: float
    e_m: float


def obstacle_geometry(x_m: float, y_m: float, obstacle: ObstacleState) -> ObstacleGeometry:
    """Eqs. (31)-(35) for the robot at ``(x, y)`` [m] and ``obstacle``."""
    dx, dy = x_m - obstacle.x_m, y_m - obstacle.y_m
    dist = math.hypot(dx, dy)
    phi = math.atan2(dy, dx)
    vx, vy = obstacle.vx_mps, obstacle.vy_mps
    u_o = math.hypot(vx, vy)
    course = math.atan2(vy, vx) if u_o > 0.0 else 0.0
    # V_o = U_o cos(phi - beta_o), eq. (34), written as a projection (exact, no trig).
    v_o = (vx * dx + vy * dy) / dist if dist > 0.0 else 0.0
    return ObstacleGeometry(dist, phi, u_o, course, v_o, obstacle.safe_radius_m - dist)


def k_term(*, speed_mps: float, radial_speed_mps: float, e_m: float, lookahead_m: float) -> float:
    """The obstacle-motion term ``k`` of eqs. (36)-(40) [m].

    Solves ``a k^2 + b k + c = 0`` with ``a = U^2 - V_o^2`` (38), ``b = -2 V_o^2 e`` (39),
    ``c = -V_o^2 (Delta^2 + e^2)`` (40) and takes the root with the sign of ``V_o``:
    ``k = (-b + sign(V_o) sqrt(b^2 - 4 a c)) / (2 a)`` (37); ``k = 0`` when ``V_o = 0``.

    Args:
        speed_mps: The robot's speed ``U = sqrt(u_des^2 + v^2)`` [m/s].
        radial_speed_mps: ``V_o`` [m/s].
        e_m: ``e`` [m] (35).
        lookahead_m: ``Delta_oa`` > 0 [m].

    Raises:
        InfeasibleError: ``|V_o| >= U`` (the obstacle closes or recedes faster than the robot
            can move, so no real root exists); never divides by ``a <= 0``.
    """
    v_o = radial_speed_mps
    if v_o == 0.0:
        return 0.0
    a = speed_mps * speed_mps - v_o * v_o
    if not a > 0.0:
        raise InfeasibleError(
            f"obstacle radial speed |V_o| = {abs(v_o):.3g} m/s is not below the robot speed "
            f"U = {speed_mps:.3g} m/s: the k term (37) has no real root"
        )
    v2 = v_o * v_o
    b = -2.0 * v2 * e_m
    c = -v2 * (lookahead_m * lookahead_m + e_m * e_m)
    root = math.sqrt(b * b - 4.0 * a * c)
    return (-b + math.copysign(root, v_o)) / (2.0 * a)


class KTerm(NamedTuple):
    """``k`` [m] and whether it is the exact root (False: |V_o| was saturated)."""

    k_m: float
    feasible: bool


def k_term_saturated(
    *, speed_mps: float, radial_speed_mps: float, e_m: float, lookahead_m: float
) -> KTerm:
    """Like :func:`k_term`, but reports instead of raising when ``|V_o| >= U``.

    The infeasible case uses ``|V_o| = INFEASIBLE_RATIO * U`` (a large ``k``, i.e. the heading
    that moves fastest away from or towards the circle) and returns ``feasible=False`` so that
    the caller records the situation.
    """
    v_o = radial_speed_mps
    limit = INFEASIBLE_RATIO * speed_mps
    if abs(v_o) < limit:
        return KTerm(
            k_term(speed_mps=speed_mps, radial_speed_mps=v_o, e_m=e_m, lookahead_m=lookahead_m),
            True,
        )
    v_o = math.copysign(limit, v_o)
    return KTerm(
        k_term(speed_mps=speed_mps, radial_speed_mps=v_o, e_m=e_m, lookahead_m=lookahead_m), False
    )


def avoidance_heading(
    phi_rad: float, e_m: float, k_m: float, lam: int, *, lookahead_m: float, beta_des_rad: float
) -> float:
    """Eq. (30): ``psi_oa = phi + lambda (pi/2 - atan((e + k) / Delta)) - beta_des`` [rad].

    Args:
        phi_rad: Bearing obstacle -> robot (32) [rad].
        e_m: Safe-circle error (35) [m].
        k_m: Obstacle-motion term (37) [m].
        lam: ``+1`` or ``-1`` (direction about the obstacle).
        lookahead_m: ``Delta_oa`` > 0 [m].
        beta_des_rad: Side-slip term of (28) [rad].
    """
    psi = phi_rad + lam * (0.5 * math.pi - math.atan((e_m + k_m) / lookahead_m)) - beta_des_rad
    return math.remainder(psi, 2.0 * math.pi)


def distance_rate(
    speed_mps: float, phi_rad: float, psi_rad: float, beta_rad: float, radial_speed_mps: float
) -> float:
    """Eq. (42): ``sigma_dot = U cos(phi - psi - beta) - V_o`` [m/s]."""
    return speed_mps * math.cos(phi_rad - psi_rad - beta_rad) - radial_speed_mps
