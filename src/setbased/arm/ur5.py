"""UR5 presets: the paper's Table 1 and Universal Robots' nominal DH values.

Joint limits come from the UR5 data sheet: every joint turns +-360 deg, and every joint's
speed is limited to 180 deg/s = pi rad/s (the nominal figure UR publishes for the UR5; the
"base and shoulder" versus "wrist" distinction of later models does not apply).
"""

from __future__ import annotations

import math

import numpy as np

from setbased._validation import FloatArray
from setbased.arm.dh import DHChain
from setbased.errors import InvalidParameterError

__all__ = [
    "UR5_JOINT_LIMITS_RAD",
    "UR5_JOINT_SPEED_LIMITS_RPS",
    "UR5_PRESETS",
    "ur5",
]

_HALF_PI = math.pi / 2.0

#: Preset name -> (a [m], d [m]); alpha = (pi/2, 0, 0, pi/2, -pi/2, 0) for both.
UR5_PRESETS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    # Table 1 of the paper (rounded to the millimetre).
    "paper": ((0.0, -0.425, -0.392, 0.0, 0.0, 0.0), (0.089, 0.0, 0.0, 0.109, 0.095, 0.082)),
    # Universal Robots' published nominal values.
    "nominal": (
        (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0),
        (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823),
    ),
}

_ALPHA_RAD = (_HALF_PI, 0.0, 0.0, _HALF_PI, -_HALF_PI, 0.0)

#: Joint position limits [rad], shape (2, 6): row 0 lower, row 1 upper (+-2 pi).
UR5_JOINT_LIMITS_RAD: FloatArray = np.array([[-2.0 * math.pi] * 6, [2.0 * math.pi] * 6])

#: Joint speed limits [rad/s], shape (6,): pi rad/s (180 deg/s) for every joint.
UR5_JOINT_SPEED_LIMITS_RPS: FloatArray = np.full(6, math.pi)


def ur5(preset: str = "paper") -> DHChain:
    """The UR5 as a :class:`DHChain`.

    Args:
        preset: ``"paper"`` (Table 1 of the paper) or ``"nominal"`` (Universal Robots' values).

    Raises:
        InvalidParameterError: unknown preset.
    """
    if preset not in UR5_PRESETS:
        known = ", ".join(sorted(UR5_PRESETS))
        raise InvalidParameterError("preset", preset, f"must be one of {known}")
    a, d = UR5_PRESETS[preset]
    return DHChain.from_table(a_m=a, alpha_rad=_ALPHA_RAD, d_m=d, name=f"ur5-{preset}")
