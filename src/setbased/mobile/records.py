"""Records shared by Algorithms 3-5: the mode, the memory carried between steps, the options
and the per-step output; plus eq. (30) with the k term for one obstacle and direction.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

from setbased._validation import nonnegative_float, positive_float
from setbased.errors import InvalidParameterError
from setbased.mobile.avoidance import ObstacleGeometry, avoidance_heading, k_term_saturated
from setbased.mobile.colregs import Situation, check_classifier

__all__ = ["GuidanceMemory", "GuidanceOutput", "GuidanceParams", "Mode", "oa_heading"]


class Mode(IntEnum):
    """Active mode of the mobile-robot guidance (Algorithm 3)."""

    PATH_FOLLOWING = 0
    OBSTACLE_AVOIDANCE = 1


class GuidanceMemory(NamedTuple):
    """State carried between guidance steps (Algorithm 3 line 2, Algorithm 4 lines 3-4).

    Attributes:
        last_mode: Mode of the previous step.
        lam: Latched direction (+1 clockwise, -1 counter-clockwise in NED).
        active: Index of the previously active obstacle in the list passed (-1: none).
        situation: COLREGs situation found when avoidance started.
    """

    last_mode: Mode = Mode.PATH_FOLLOWING
    lam: int = -1
    active: int = -1
    situation: Situation = Situation.NO_CONFLICT


@dataclass(frozen=True)
class GuidanceParams:
    """Options of Algorithms 3-5.

    Attributes:
        lookahead_oa_m: ``Delta_oa`` of eq. (30) [m].
        surge_des_mps: ``u_des`` [m/s].
        classifier: COLREGs classifier (``"omega"`` or ``"bearing"``) for Algorithm 3 and for
            ``single_rule="colregs"``.
        single_rule: Algorithm 4 with one engaged *moving* obstacle: ``"behind"`` (Algorithm 5
            lines 2-9: pass behind it via omega) or ``"colregs"`` (Section 6.2 lambda rule).
        k1: Heading-change weight of the cost function [1/rad] (Algorithm 5 line 15).
        k2: Distance-rate weight [s/m] (Algorithm 5 line 15).
    """

    lookahead_oa_m: float
    surge_des_mps: float
    classifier: str = "omega"
    single_rule: str = "behind"
    k1: float = 0.03
    k2: float = 1.0

    def __post_init__(self) -> None:
        positive_float("lookahead_oa_m", self.lookahead_oa_m)
        positive_float("surge_des_mps", self.surge_des_mps)
        check_classifier(self.classifier)
        if self.single_rule not in ("behind", "colregs"):
            raise InvalidParameterError(
                "single_rule", self.single_rule, "must be 'behind' or 'colregs'"
            )
        nonnegative_float("k1", self.k1)
        nonnegative_float("k2", self.k2)


class GuidanceOutput(NamedTuple):
    """One guidance step: the heading set-point and everything needed to explain it.

    Attributes:
        psi_des_rad: Desired heading [rad] (``psi_pf`` or ``psi_oa``).
        mode: Active mode.
        active: Index of the active obstacle (-1 in path following).
        lam: Direction used (latched; meaningful in avoidance).
        situation: COLREGs situation latched when avoidance started.
        sigma_m: ``sigma_a`` (41) per obstacle [m], length n.
        sigma_rate_mps: Distance rate under path following per obstacle [m/s], length n.
        engaged: ``sigma_a <= R_m`` per obstacle, length n.
        k_m: ``k`` of the active obstacle [m] (0 in path following).
        k_feasible: False if ``|V_o| >= U`` for the active obstacle (k saturated).
        memory: Memory for the next step.
    """

    psi_des_rad: float
    mode: Mode
    active: int
    lam: int
    situation: Situation
    sigma_m: tuple[float, ...]
    sigma_rate_mps: tuple[float, ...]
    engaged: tuple[bool, ...]
    k_m: float
    k_feasible: bool
    memory: GuidanceMemory


def oa_heading(
    geo: ObstacleGeometry, lam: int, speed: float, beta: float, params: GuidanceParams
) -> tuple[float, float, bool]:
    """Eq. (30) with the k of (36)-(40) for one obstacle and direction.

    Args:
        geo: Geometry of the obstacle (31)-(35).
        lam: +1 or -1.
        speed: ``U = sqrt(u_des^2 + v^2)`` [m/s].
        beta: ``beta_des`` [rad].
        params: Options (``lookahead_oa_m``).

    Returns:
        ``(psi_oa [rad], k [m], feasible)``; ``feasible`` is False when k was saturated.
    """
    kt = k_term_saturated(
        speed_mps=speed,
        radial_speed_mps=geo.radial_speed_mps,
        e_m=geo.e_m,
        lookahead_m=params.lookahead_oa_m,
    )
    psi = avoidance_heading(
        geo.phi_rad, geo.e_m, kt.k_m, lam, lookahead_m=params.lookahead_oa_m, beta_des_rad=beta
    )
    return psi, kt.k_m, kt.feasible
