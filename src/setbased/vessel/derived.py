"""Guidance parameters derived from speed, turning ability and closing speed (extension).

The paper tunes ``Delta_pf = 150 m``, ``Delta_oa = 100 m`` and ``R_m - R_s = 400 m`` for
R/V Gunnerus at 4 m/s. Those values are unsafe at other speeds (docs/vessel.md), so defaults are
derived here from what the ship can do (``docs/vessel.md``, "Derived parameters"):

* turning radius ``rho = U / r_max`` [m] (``r_max``: the largest yaw rate the ship reaches)
  and lag distance ``L = U T`` [m] (``T``: the time the heading response needs to start
  turning, e.g. the heading time constant);
* look-ahead of the avoidance law (30): ``Delta_oa = 2 (rho + L)``. Eq. (30) converges onto
  the circle along a curve whose radius scales with ``Delta_oa``; it must be a few turning
  radii, or the law asks for turns the ship cannot make and it overshoots into ``R_s``. The
  paper's 100 m at 4 m/s (``rho = 38 m``) satisfies ``Delta_oa >= rho``, the hard limit
  :func:`check_lookahead` enforces;
* look-ahead of LOS (28): ``Delta_pf = 1.5 Delta_oa`` (the paper's ratio 150 / 100);
* smallest mode margin ``R_m - R_s``: from engagement at ``R_m`` the worst case is a ship
  dead ahead closing at ``W = U + U_o``. The ship needs ``T + (pi / 2) / r_max`` to turn the
  90 deg onto the tangent, during which the range falls by ``W (T + pi / (2 r_max))``; then
  the law needs about ``Delta_oa`` of range to settle on its circle:
  ``R_m - R_s >= W (T + pi / (2 r_max)) + Delta_oa``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from setbased._validation import nonnegative_float, positive_float

__all__ = [
    "DerivedParams",
    "TurningAbility",
    "derive",
    "min_mode_margin_m",
]

#: Look-ahead of (30) in turning-plus-lag lengths.
LOOKAHEAD_OA_FACTOR = 2.0
#: ``Delta_pf / Delta_oa`` (the paper's 150 m / 100 m).
LOOKAHEAD_PF_RATIO = 1.5


class TurningAbility(NamedTuple):
    """How fast a ship turns.

    Attributes:
        max_yaw_rate_radps: Largest yaw rate ``r_max`` [rad/s].
        lag_s: Time before the turn develops ``T`` [s].
    """

    max_yaw_rate_radps: float
    lag_s: float


class DerivedParams(NamedTuple):
    """Derived defaults for one speed.

    Attributes:
        turning_radius_m: ``rho = U / r_max`` [m].
        lookahead_oa_m: ``Delta_oa`` [m].
        lookahead_pf_m: ``Delta_pf`` [m].
    """

    turning_radius_m: float
    lookahead_oa_m: float
    lookahead_pf_m: float


def derive(speed_mps: float, turning: TurningAbility) -> DerivedParams:
    """Look-ahead defaults for a ship at ``speed_mps`` [m/s] (module docstring)."""
    u = positive_float("speed_mps", speed_mps)
    rho = u / positive_float("max_yaw_rate_radps", turning.max_yaw_rate_radps)
    lag = u * nonnegative_float("lag_s", turning.lag_s)
    oa = LOOKAHEAD_OA_FACTOR * (rho + lag)
    return DerivedParams(rho, oa, LOOKAHEAD_PF_RATIO * oa)


def min_mode_margin_m(
    *,
    speed_mps: float,
    target_speed_mps: float,
    turning: TurningAbility,
    lookahead_oa_m: float,
) -> float:
    """Smallest ``R_m - R_s`` [m] that lets the ship settle on ``R_s`` (module docstring).

    Args:
        speed_mps: Own speed over ground ``U`` [m/s].
        target_speed_mps: The obstacle's speed ``U_o`` [m/s] (0 for an island).
        turning: Own turning ability.
        lookahead_oa_m: ``Delta_oa`` [m].
    """
    closing = speed_mps + target_speed_mps
    t_turn = turning.lag_s + 0.5 * math.pi / turning.max_yaw_rate_radps
    return closing * t_turn + lookahead_oa_m
