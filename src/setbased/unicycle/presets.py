"""Controller presets: the paper's constants for the GRITSBot and ones derived for the GTernal.

The paper (Section 9.1, eq. (52)-(55)) used R_s = 0.08 m, R_m = 0.22 m, u_des = 0.08 m/s,
Delta = 0.10 m, k1 = 0.03, k2 = 1.0 on GRITSBots (diameter 0.08 m). Today's robots are
larger and the Robotarium judges them with an offset collider, so the derivation in
``docs/unicycle.md`` gives (all in :func:`derive_preset`):

* R_s > d_c + 2 o_c (collider diameter plus twice its offset, 0.185 m): two robots whose axle
  centres stay at least R_s apart can never be flagged, whatever their headings;
* R_m and Delta scaled with R_s (the paper's geometry magnified by s = R_s / 0.08 = 2.5:
  R_m = 0.55 m, Delta = 0.25 m), u_des, k1 and k2 kept. The turn into the safe circle then
  has the paper's shape at 2.5 times the size, which the slower relative turn rate needs
  (smaller R_m or Delta let agents dip below R_s, see the table in the docs);
* the angular limit w of ``create_si_to_uni_dynamics`` such that the largest command
  (v = u_des, omega = 2 w at a heading error of pi) keeps both wheels below their limit:
  u_des + w L <= omega_max r, with a 10 % margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from setbased.platforms.unicycle import GRITSBOT, GTERNAL, RobotParams
from setbased.unicycle.kernel import ControllerParams

__all__ = [
    "PAPER_ANGULAR_LIMIT",
    "PAPER_PARAMS",
    "PRESETS",
    "Preset",
    "angular_limit_for",
    "derive_preset",
]

#: Margin of the derived safe radius above the collider's reach [m].
SAFE_MARGIN_M = 0.015
#: Crowd extension: R_m / R_s and Delta / R_s of a derived preset (0.35 m and 0.16 m for
#: the GTernal: measured in random arena crowds, docs/unicycle.md).
CROWD_MODE_RADIUS_RATIO = 1.75
CROWD_LOOKAHEAD_RATIO = 0.8


@dataclass(frozen=True)
class Preset:
    """A robot together with controller constants that suit it.

    Attributes:
        name: Preset name used in scenario files (``"paper"``, ``"gternal"``).
        robot: Robot constants.
        params: Controller constants.
        angular_velocity_limit: w of ``create_si_to_uni_dynamics`` [rad/s].
        crowd_mode_radius_m: R_m with the crowd extension on (safety then comes from the
            speed task, and a smaller R_m engages fewer agents at once: fewer detours) [m].
        crowd_lookahead_m: Delta with the crowd extension on [m].
    """

    name: str
    robot: RobotParams
    params: ControllerParams
    angular_velocity_limit: float
    crowd_mode_radius_m: float
    crowd_lookahead_m: float


def angular_limit_for(robot: RobotParams, speed_mps: float, *, margin: float = 0.9) -> float:
    """Largest w with u_des + w L <= margin * omega_wheel r (legal wheels at any error) [rad/s].

    ``si_to_uni`` gives |v| <= u_des and |omega| <= w |error| / (pi / 2) <= 2 w, so the faster
    wheel turns at most (u_des + w L) / r.
    """
    return (margin * robot.max_linear_speed_mps - speed_mps) / robot.axle_length_m


#: The paper's preset keeps the Robotarium's default angular limit pi / 2 [rad/s]: with
#: u_des = 0.08 m/s on a 0.1 m/s robot the legal-wheel limit would be a sluggish 0.2 rad/s,
#: so the GRITSBot's wheels saturate on sharp turns (actuator warnings, which the Robotarium
#: accepts), as they did in the paper's runs.
PAPER_ANGULAR_LIMIT = math.pi / 2

#: The paper's constants, eq. (52)-(55) and Section 9.1 (k1, k2).
PAPER_PARAMS = ControllerParams(
    safe_radius_m=0.08,
    mode_radius_m=0.22,
    speed_mps=0.08,
    lookahead_m=0.10,
    k1=0.03,
    k2=1.0,
    dt_s=GRITSBOT.dt_s,
)


def derive_preset(robot: RobotParams, *, name: str) -> Preset:
    """Constants for ``robot`` derived from the paper's (see the module docstring)."""
    safe = max(PAPER_PARAMS.safe_radius_m, robot.collision_distance_max_m + SAFE_MARGIN_M)
    scale = round(safe / PAPER_PARAMS.safe_radius_m, 3)
    params = replace(
        PAPER_PARAMS,
        safe_radius_m=round(safe, 3),
        mode_radius_m=round(PAPER_PARAMS.mode_radius_m * scale, 3),
        lookahead_m=round(PAPER_PARAMS.lookahead_m * scale, 3),
        dt_s=robot.dt_s,
    )
    limit = angular_limit_for(robot, params.speed_mps)
    return Preset(
        name=name,
        robot=robot,
        params=params,
        angular_velocity_limit=round(limit, 3),
        crowd_mode_radius_m=round(CROWD_MODE_RADIUS_RATIO * params.safe_radius_m, 3),
        crowd_lookahead_m=round(CROWD_LOOKAHEAD_RATIO * params.safe_radius_m, 3),
    )


#: Presets by name: ``paper`` (GRITSBot, eq. (52)-(55)) and ``gternal`` (today's robots).
PRESETS: dict[str, Preset] = {
    "paper": Preset(
        name="paper",
        robot=GRITSBOT,
        params=PAPER_PARAMS,
        angular_velocity_limit=PAPER_ANGULAR_LIMIT,
        crowd_mode_radius_m=PAPER_PARAMS.mode_radius_m,
        crowd_lookahead_m=PAPER_PARAMS.lookahead_m,
    ),
    "gternal": derive_preset(GTERNAL, name="gternal"),
}
