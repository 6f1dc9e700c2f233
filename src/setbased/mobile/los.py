"""Line-of-sight (LOS) path-following guidance, eq. (28), with the side-slip term.

    psi_pf = gamma_p(theta) - atan(y_e / Delta) - atan(v / u_des)

where ``atan(v / u_des) = beta_des`` compensates the sway (side-slip) of an underactuated
vessel. For unicycles ``v = 0`` and (28) reduces to (58). Under a current, pass ``u`` and
``v`` in one frame; the vessel loop uses the body-frame velocity over ground, so that
``atan2(v, u)`` is the crab angle between heading and course over ground (``docs/vessel.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from setbased.errors import InvalidParameterError
from setbased.mobile.angles import wrap_to_pi
from setbased.mobile.paths import Path

__all__ = ["LosOutput", "los_guidance", "los_heading", "side_slip"]


def side_slip(sway_mps: float, surge_des_mps: float) -> float:
    """The desired side-slip angle ``beta_des = atan(v / u_des)`` of eq. (28) [rad].

    Args:
        sway_mps: Sway velocity ``v`` [m/s] (0 for unicycles).
        surge_des_mps: Desired surge speed ``u_des`` > 0 [m/s].
    """
    return math.atan2(sway_mps, surge_des_mps)


def los_heading(
    gamma_p_rad: float,
    cross_track_m: float,
    *,
    lookahead_m: float,
    sway_mps: float = 0.0,
    surge_des_mps: float = 1.0,
) -> float:
    """Eq. (28): the LOS heading ``psi_pf`` [rad], wrapped to [-pi, pi].

    Args:
        gamma_p_rad: Path tangent angle ``gamma_p(theta)`` [rad].
        cross_track_m: Cross-track error ``y_e`` [m].
        lookahead_m: Look-ahead distance ``Delta`` > 0 [m].
        sway_mps: Sway velocity ``v`` [m/s] for the side-slip term (0 for unicycles).
        surge_des_mps: Desired surge speed ``u_des`` > 0 [m/s].
    """
    if not lookahead_m > 0.0:
        raise InvalidParameterError("lookahead_m", lookahead_m, "must be positive")
    return wrap_to_pi(
        gamma_p_rad - math.atan(cross_track_m / lookahead_m) - side_slip(sway_mps, surge_des_mps)
    )


@dataclass(frozen=True)
class LosOutput:
    """Result of one LOS guidance evaluation.

    Attributes:
        psi_pf_rad: LOS heading of eq. (28) [rad].
        theta: Updated path parameter.
        gamma_p_rad: Path tangent angle at ``theta`` [rad].
        cross_track_m: Cross-track error ``y_e`` [m].
        beta_des_rad: Side-slip term ``atan(v / u_des)`` [rad].
    """

    psi_pf_rad: float
    theta: float
    gamma_p_rad: float
    cross_track_m: float
    beta_des_rad: float


def los_guidance(
    path: Path,
    theta: float,
    x_m: float,
    y_m: float,
    *,
    lookahead_m: float,
    surge_des_mps: float,
    sway_mps: float = 0.0,
) -> LosOutput:
    """Update the path parameter at ``(x, y)`` and evaluate eq. (28).

    Args:
        path: The desired path.
        theta: Previous path parameter (use ``path.project(x, y)`` the first time).
        x_m, y_m: Robot position [m].
        lookahead_m: ``Delta_pf`` > 0 [m].
        surge_des_mps: ``u_des`` > 0 [m/s].
        sway_mps: ``v`` [m/s] (0 for unicycles).

    Returns:
        The heading, the new ``theta`` and the path-frame errors.
    """
    theta = path.update_theta(theta, x_m, y_m)
    gamma, y_e = path.cross_track_xy(theta, x_m, y_m)
    psi = los_heading(
        gamma, y_e, lookahead_m=lookahead_m, sway_mps=sway_mps, surge_des_mps=surge_des_mps
    )
    return LosOutput(psi, theta, gamma, y_e, side_slip(sway_mps, surge_des_mps))
