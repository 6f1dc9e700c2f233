"""COLREGs situation classification and the choice of lambda (Section 6.2, Fig. 9).

Two classifiers, selected by name (the scenario field ``colregs_classifier``):

``"omega"`` (the paper, Fig. 9b)
    Uses only the contact angle ``omega = wrap(phi - beta_o)``: the angle from the obstacle's
    course to the line from the obstacle to the own ship (positive: the own ship is on the
    obstacle's starboard side in NED). ``|omega| > 112.5 deg`` overtaking (own ship behind the
    obstacle), ``alpha_ho <= omega <= 112.5 deg`` crossing from left,
    ``-112.5 <= omega <= -alpha_ho`` crossing from right, ``|omega| < alpha_ho`` head-on.
    The paper does not state ``alpha_ho``; we use 22.5 deg (two compass points, the same
    granularity as the 112.5 deg stern sector of Rule 13, and wide enough that a ship a few
    degrees off the reciprocal course is still "head-on").

``"bearing"`` (Woerner 2016, Minne 2017)
    Also uses the relative bearing ``beta`` of the obstacle seen from the own ship, which
    separates "head-on" from "own ship ahead of a ship going the same way" (overtaken).

lambda (Section 6.2): ``-1`` (counter-clockwise about the obstacle in NED, a starboard turn)
for head-on and both crossings; otherwise the lambda whose ``psi_oa`` is closer to the
current heading (the less sharp turn). A stationary obstacle is always ``STATIONARY``.
"""

from __future__ import annotations

import math
from enum import Enum

from setbased.errors import InvalidParameterError
from setbased.mobile.angles import angle_diff, wrap_to_2pi, wrap_to_pi
from setbased.mobile.avoidance import ObstacleState

__all__ = [
    "CLASSIFIERS",
    "HEAD_ON_HALF_ANGLE_RAD",
    "Situation",
    "check_classifier",
    "classify",
    "classify_bearing",
    "classify_omega",
    "colregs_lambda",
    "contact_angle",
    "less_sharp_lambda",
]

#: ``alpha_ho`` of Fig. 9b [rad] (our choice, see the module docstring).
HEAD_ON_HALF_ANGLE_RAD = math.radians(22.5)
#: Rule 13: more than 22.5 deg abaft the beam, i.e. ``|omega| > 112.5 deg`` [rad].
STERN_SECTOR_RAD = math.radians(112.5)

#: Known classifier names.
CLASSIFIERS = ("omega", "bearing")


class Situation(str, Enum):
    """COLREGs situation of the own ship with respect to one obstacle."""

    STATIONARY = "stationary"
    HEAD_ON = "head-on"
    CROSSING_FROM_RIGHT = "crossing-from-right"
    CROSSING_FROM_LEFT = "crossing-from-left"
    OVERTAKING = "overtaking"
    OVERTAKEN = "overtaken"
    NO_CONFLICT = "no-conflict"

    @property
    def code(self) -> int:
        """Small integer code for recorded series (0 ... 6, in declaration order)."""
        return _CODES[self]


_CODES = {s: i for i, s in enumerate(Situation)}

#: Situations in which COLREGs require a starboard turn, lambda = -1.
_STARBOARD = (Situation.HEAD_ON, Situation.CROSSING_FROM_RIGHT, Situation.CROSSING_FROM_LEFT)


def check_classifier(name: str) -> str:
    """Return ``name`` if it is a known classifier, else raise :class:`InvalidParameterError`."""
    if name not in CLASSIFIERS:
        raise InvalidParameterError(
            "colregs_classifier", name, f"unknown classifier (known: {', '.join(CLASSIFIERS)})"
        )
    return name


def contact_angle(x_m: float, y_m: float, obstacle: ObstacleState) -> float:
    """``omega`` of Fig. 9b [rad]: obstacle course -> line obstacle-to-own-ship, in [-pi, pi]."""
    phi = math.atan2(y_m - obstacle.y_m, x_m - obstacle.x_m)
    return wrap_to_pi(phi - math.atan2(obstacle.vy_mps, obstacle.vx_mps))


def classify_omega(
    omega_rad: float, *, head_on_half_angle_rad: float = HEAD_ON_HALF_ANGLE_RAD
) -> Situation:
    """The paper's classification by the contact angle ``omega`` alone (Fig. 9b)."""
    if abs(omega_rad) > STERN_SECTOR_RAD:
        return Situation.OVERTAKING
    if omega_rad >= head_on_half_angle_rad:
        return Situation.CROSSING_FROM_LEFT
    if omega_rad <= -head_on_half_angle_rad:
        return Situation.CROSSING_FROM_RIGHT
    return Situation.HEAD_ON


def classify_bearing(
    *, x_m: float, y_m: float, psi_rad: float, speed_mps: float, obstacle: ObstacleState
) -> Situation:
    """Woerner-style classification by relative bearing ``beta`` and contact angle ``alpha``.

    ``beta`` is the obstacle's bearing relative to the own heading, ``alpha`` the own ship's
    bearing relative to the obstacle's course (``omega``). Sectors (deg), checked in order:
    overtaken, overtaking, head-on (both within 13), crossing from right (give way:
    ``beta in (0, 112.5)``, ``alpha in (-112.5, 10)``), crossing from left (stand on).
    """
    beta = angle_diff(math.atan2(obstacle.y_m - y_m, obstacle.x_m - x_m), psi_rad)
    alpha = contact_angle(x_m, y_m, obstacle)
    beta360, alpha360 = math.degrees(wrap_to_2pi(beta)), math.degrees(wrap_to_2pi(alpha))
    beta180, alpha180 = math.degrees(beta), math.degrees(alpha)
    u_o = math.hypot(obstacle.vx_mps, obstacle.vy_mps)
    if 112.5 < beta360 < 247.5 and abs(alpha180) < 45.0 and speed_mps < u_o:
        return Situation.OVERTAKEN
    if 112.5 < alpha360 < 247.5 and abs(beta180) < 45.0 and speed_mps > u_o:
        return Situation.OVERTAKING
    if abs(beta180) < 13.0 and abs(alpha180) < 13.0:
        return Situation.HEAD_ON
    if 0.0 < beta180 < 112.5 and -112.5 < alpha180 < 10.0:
        return Situation.CROSSING_FROM_RIGHT
    if 0.0 < alpha180 < 112.5 and -112.5 < beta180 < 10.0:
        return Situation.CROSSING_FROM_LEFT
    return Situation.NO_CONFLICT


def classify(
    name: str,
    *,
    x_m: float,
    y_m: float,
    psi_rad: float,
    speed_mps: float,
    obstacle: ObstacleState,
) -> Situation:
    """Classify with the classifier ``name`` (``"omega"`` or ``"bearing"``).

    Args:
        name: Classifier name; unknown names raise :class:`InvalidParameterError`.
        x_m, y_m: Own position [m].
        psi_rad: Own heading [rad].
        speed_mps: Own speed [m/s].
        obstacle: The obstacle; a stationary one is always :attr:`Situation.STATIONARY`.
    """
    check_classifier(name)
    if obstacle.vx_mps == 0.0 and obstacle.vy_mps == 0.0:
        return Situation.STATIONARY
    if name == "omega":
        return classify_omega(contact_angle(x_m, y_m, obstacle))
    return classify_bearing(
        x_m=x_m, y_m=y_m, psi_rad=psi_rad, speed_mps=speed_mps, obstacle=obstacle
    )


def less_sharp_lambda(psi_rad: float, psi_oa_cw_rad: float, psi_oa_ccw_rad: float) -> int:
    """The lambda whose avoidance heading is closer to ``psi`` (ties: -1, starboard).

    Args:
        psi_rad: Current heading [rad].
        psi_oa_cw_rad: ``psi_oa(lambda=+1)`` [rad].
        psi_oa_ccw_rad: ``psi_oa(lambda=-1)`` [rad].
    """
    cw = abs(angle_diff(psi_rad, psi_oa_cw_rad))
    ccw = abs(angle_diff(psi_rad, psi_oa_ccw_rad))
    return 1 if cw < ccw else -1


def colregs_lambda(
    situation: Situation, psi_rad: float, psi_oa_cw_rad: float, psi_oa_ccw_rad: float
) -> int:
    """Section 6.2: ``-1`` for head-on and crossings, else :func:`less_sharp_lambda`."""
    if situation in _STARBOARD:
        return -1
    return less_sharp_lambda(psi_rad, psi_oa_cw_rad, psi_oa_ccw_rad)
