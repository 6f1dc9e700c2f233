"""Angle helpers for planar mobile robots (radians throughout).

Heading and bearing angles follow the planar convention of ``docs/architecture.md``: measured
from the x axis towards the y axis (clockwise from north in NED, anticlockwise in the
Robotarium frame). Every function here is pure scalar math, cheap enough for a 10 Hz loop
with hundreds of agents.
"""

from __future__ import annotations

import math

__all__ = ["angle_diff", "bearing", "wrap_to_2pi", "wrap_to_pi"]

_TWO_PI = 2.0 * math.pi


def wrap_to_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi] [rad] (``math.remainder``: exact, branch free)."""
    return math.remainder(angle_rad, _TWO_PI)


def wrap_to_2pi(angle_rad: float) -> float:
    """Wrap an angle to [0, 2 pi) [rad]."""
    out = math.fmod(angle_rad, _TWO_PI)
    return out + _TWO_PI if out < 0.0 else out


def angle_diff(a_rad: float, b_rad: float) -> float:
    """Signed smallest difference ``a - b`` wrapped to [-pi, pi] [rad]."""
    return math.remainder(a_rad - b_rad, _TWO_PI)


def bearing(from_x_m: float, from_y_m: float, to_x_m: float, to_y_m: float) -> float:
    """Direction [rad] of the vector from ``(from_x, from_y)`` to ``(to_x, to_y)``.

    ``bearing(x_o, y_o, x, y)`` is phi of eq. (32): the bearing from an obstacle to the robot.
    """
    return math.atan2(to_y_m - from_y_m, to_x_m - from_x_m)
