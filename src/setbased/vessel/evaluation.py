"""COLREGs compliance of a finished encounter, per target ship (rules 8 and 13-17).

In the spirit of Woerner's rule-based scoring (Woerner 2016; ``reference/baselines.md``), but
pass/fail with reasons instead of a score. Per target ship (islands are not judged):

* **Encounter type** at first engagement (the first step inside the target's ``R_m``):
  Woerner's bearing/aspect sectors (:func:`setbased.vessel.rules.encounter_type`: head-on both
  within 13 deg; give-way crossing ``beta in (0, 112.5)``, ``alpha in (-112.5, 10)``; stand-on
  crossing ``alpha in (0, 112.5)``, ``beta in (-112.5, 10)``; overtaking / overtaken by the
  stern sector and speeds), the paper's contact-angle sectors where those leave a gap, and a
  crossing with both bearings within 22.5 deg taken as head-on (rule 14(c)). Never
  engaged: ``"not-engaged"``, passed.
* **Course changes** are measured from the heading at engagement; a *manoeuvre* is the first
  change larger than :data:`DETECTABLE_DEG` (positive: to starboard); *apparent* means a
  change of at least :data:`APPARENT_DEG` (Woerner's 30 deg). A turn in progress at
  engagement (heading rate at least :data:`TURNING_DEG_S`, for the path or another ship)
  that the ship is already countering (its commanded heading, when the result has one, on
  the other side of its heading) is not an action for this ship: the swing until the
  heading's rate first changes sign is the ship's inertia, so the changes are measured from
  the heading there, if that comes within :data:`TURN_SETTLE_S` (``course_reference_s``; a
  turn still commanded, or one that goes on longer, is judged from engagement as any
  other). Since 2026-12-21; before, a Gunnerus swinging to port at 4.7 deg/s as a head-on
  ship engaged, which the controller countered at once, was failed for the 8-11 deg it
  took the ship to stop.
* **Safety** (every type): the range stays above ``R_s`` less :data:`RANGE_TOLERANCE_M`.
* **Rule 14, head-on**: the first manoeuvre is to starboard (none needed if, at engagement, the
  two ships' straight lines already pass at least ``R_s`` apart: no risk of collision, to
  which rule 14 is limited; since 2026-12-21), and the own ship passes on the
  target's port side (rule 14(a), "each shall pass on the port side of the other", for the
  own ship's part): the side of the target's course line the own ship is on when it first
  comes abeam of the target after engagement (from ahead of the target to abeam or astern,
  along its course; the target keeps its course, so this frame is defined throughout), or,
  if it never does within the run, where it came nearest to abeam (a very slow target the
  own ship went round ahead of). In a usual pass this is the side at the CPA in either
  ship's frame. It differs when the hold-distance law turns the own ship round to
  run from a fast head-on ship: the least range then comes during the turn, before any
  pass, with the target astern. Before 2026-12-21 the side was judged by the own heading at
  that least range (``passed_on``, still reported), which judged the turn, not the pass.
* **Rules 15-16, give-way crossing**: the own ship does not cross the target's track less
  than ``R_m`` ahead of it (crossing farther ahead, or astern, or not at all passes); the
  action is apparent and starts no later than halfway from ``R_m`` to ``R_s`` (rule 8,
  early). Rule 16 is not judged (not listed in ``rules``) when the ships pass clear at
  engagement (straight lines at least ``R_s`` apart: no risk of collision, so no action is
  asked; since 2026-12-21).
* **Rule 17, stand-on** (crossing from port, or overtaken): no manoeuvre while the range is
  above the action radius ``R_act`` (the give-way ship's action alone could still avoid
  collision), and for a crossing ship on the own port side no turn to port.
* **Rule 13, overtaking**: keep clear (safety).

Several ships: the own ship's duties to one ship can require a manoeuvre that another ship's
rule 16 or 17 would not ask for. Rules 16 and 17 (apparent and early action; keep course,
no port turn) are therefore judged only for a target whose encounter (engagement to CPA) had
no other target inside its ``R_m``; otherwise the verdict lists them under ``relieved``.
Safety and the passing rules 14 (port-to-port) and 15 (not ahead) are always judged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.mobile.angles import angle_diff
from setbased.mobile.avoidance import ObstacleState
from setbased.mobile.colregs import Situation
from setbased.vessel.rules import encounter_type

__all__ = [
    "APPARENT_DEG",
    "DETECTABLE_DEG",
    "RANGE_TOLERANCE_M",
    "TURNING_DEG_S",
    "TURN_SETTLE_S",
    "TargetJudgement",
    "judge_target",
]

#: Smallest course change counted as a manoeuvre [deg] (Woerner: detectable 2-4 deg; LOS
#: corrections stay below this).
DETECTABLE_DEG = 5.0
#: A course change at least this large is apparent to the other ship [deg] (rule 8).
APPARENT_DEG = 30.0
#: Tolerance on the safe radius [m] (as ``safe_set_violations``).
RANGE_TOLERANCE_M = 1.0
#: Heading rate at engagement from which a turn is in progress [deg/s] (an LOS correction
#: turns more slowly).
TURNING_DEG_S = 1.0
#: Longest swing of a countered turn that is not counted as a manoeuvre [s] (the Gunnerus
#: checks its largest yaw rate, 4.7 deg/s, in about 5 s).
TURN_SETTLE_S = 10.0


@dataclass(frozen=True)
class TargetJudgement:
    """The verdict on one target ship.

    Attributes:
        name: Target name.
        encounter: Encounter type at first engagement (a :class:`Situation` value or
            ``"not-engaged"``).
        engaged_at_s: Time of first engagement [s] (None: never).
        passed: All rules that apply passed.
        reasons: One line per failed rule (empty when passed).
        rules: The rules judged (e.g. ``["safety", "14"]``).
        relieved: Rules not judged because another ship was engaged (module docstring).
        first_turn: ``"starboard"``, ``"port"`` or None (no manoeuvre).
        first_turn_range_m: Range when the first manoeuvre began [m] (None).
        max_course_change_deg: Largest course change before the CPA [deg] (signed).
        cpa_distance_m: Smallest range after engagement [m].
        cpa_time_s: Its time [s].
        passed_on: Side of the own ship the target was on at the CPA (``"port"`` /
            ``"starboard"``).
        side_of_target: Side of the target's course line the own ship passed on
            (``"port"`` / ``"starboard"``): rule 14's passing side (module docstring).
        course_reference_s: Time of the heading the course changes are measured from [s]:
            the engagement, or where a turn in progress then stopped (module docstring;
            None: never engaged).
    """

    name: str
    encounter: str
    engaged_at_s: float | None
    passed: bool
    reasons: tuple[str, ...]
    rules: tuple[str, ...]
    relieved: tuple[str, ...]
    first_turn: str | None
    first_turn_range_m: float | None
    max_course_change_deg: float
    cpa_distance_m: float
    cpa_time_s: float
    passed_on: str
    side_of_target: str
    course_reference_s: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        out = asdict(self)
        out["reasons"] = list(self.reasons)
        out["rules"] = list(self.rules)
        out["relieved"] = list(self.relieved)
        return out


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.degrees(np.remainder(a + np.pi, 2.0 * np.pi) - np.pi)
    return out


def judge_target(
    *,
    name: str,
    t_s: np.ndarray,
    own_xy_m: np.ndarray,
    psi_rad: np.ndarray,
    speed_mps: np.ndarray,
    target_xy_m: np.ndarray,
    target_velocity_ne_mps: Sequence[float],
    safe_radius_m: float,
    mode_radius_m: float,
    action_radius_m: float,
    others_engaged: np.ndarray | None = None,
    psi_des_rad: np.ndarray | None = None,
) -> TargetJudgement:
    """Judge one target over a run (module docstring).

    Args:
        name: Target name.
        t_s: Time, shape (T,) [s].
        own_xy_m: Own position (north, east), shape (T, 2) [m].
        psi_rad: Own heading, shape (T,) [rad].
        speed_mps: Own speed over ground, shape (T,) [m/s].
        target_xy_m: Target position, shape (T, 2) [m].
        target_velocity_ne_mps: Target velocity over ground (north, east) [m/s].
        safe_radius_m, mode_radius_m: ``R_s``, ``R_m`` [m].
        action_radius_m: ``R_act`` [m] for the stand-on rule.
        others_engaged: Per step, whether another target was inside its ``R_m``, shape (T,)
            (None: none was).
        psi_des_rad: The commanded heading, shape (T,) [rad], to tell a turn in progress
            that the ship is countering (module docstring; None: every turn counts).

    Raises:
        InvalidParameterError: ``t_s`` is not increasing, or ``psi_des_rad`` is not of its
            shape.
    """
    if not bool(np.all(np.diff(t_s) > 0.0)):
        raise InvalidParameterError("t_s", "not increasing", "the time stamps must increase")
    if psi_des_rad is not None and np.shape(psi_des_rad) != np.shape(t_s):
        raise InvalidParameterError(
            "psi_des_rad", np.shape(psi_des_rad), f"must have the shape of t_s, {np.shape(t_s)}"
        )
    rel = own_xy_m - target_xy_m
    rng = np.hypot(rel[:, 0], rel[:, 1])
    inside = np.flatnonzero(rng <= mode_radius_m)
    i_min_all = int(np.argmin(rng))
    side_at = _side(own_xy_m[i_min_all], psi_rad[i_min_all], target_xy_m[i_min_all])
    vn, ve = float(target_velocity_ne_mps[0]), float(target_velocity_ne_mps[1])
    own_side_at = _passing_side(own_xy_m, target_xy_m, vn, ve, 0, i_min_all)
    if not len(inside):
        return TargetJudgement(
            name, "not-engaged", None, True, (), (), (), None, None, 0.0,
            float(rng[i_min_all]), float(t_s[i_min_all]), side_at, own_side_at,
        )  # fmt: skip
    i0 = int(inside[0])
    obstacle = ObstacleState(
        float(target_xy_m[i0, 0]), float(target_xy_m[i0, 1]), vn, ve, safe_radius_m, mode_radius_m
    )
    sit = encounter_type(
        x_m=float(own_xy_m[i0, 0]),
        y_m=float(own_xy_m[i0, 1]),
        psi_rad=float(psi_rad[i0]),
        speed_mps=float(speed_mps[i0]),
        obstacle=obstacle,
    )
    i_cpa = i0 + int(np.argmin(rng[i0:]))
    i_ref = _turn_stopped(t_s, psi_rad, psi_des_rad, i0, i_cpa)
    dpsi = _wrap_deg(psi_rad[i_ref : i_cpa + 1] - psi_rad[i_ref])
    turned = np.flatnonzero(np.abs(dpsi) > DETECTABLE_DEG)
    first = int(turned[0]) if len(turned) else None
    first_turn = None if first is None else ("starboard" if dpsi[first] > 0 else "port")
    first_range = None if first is None else float(rng[i_ref + first])
    i_big = int(np.argmax(np.abs(dpsi))) if len(dpsi) else 0
    max_change = float(dpsi[i_big]) if len(dpsi) else 0.0
    passed_on = _side(own_xy_m[i_cpa], psi_rad[i_cpa], target_xy_m[i_cpa])
    side_of_target = _passing_side(own_xy_m, target_xy_m, vn, ve, i0, i_cpa)
    reasons: list[str] = []
    rules = ["safety"]
    relieved: list[str] = []
    alone = others_engaged is None or not bool(np.any(others_engaged[i0 : i_cpa + 1]))
    depth = safe_radius_m - float(np.min(rng[i0:]))
    if depth > RANGE_TOLERANCE_M:
        reasons.append(f"safety: {depth:.0f} m inside R_s")
    if sit is Situation.HEAD_ON:
        rules.append("14")
        no_risk = first_turn is None and _straight_cpa(t_s, own_xy_m, target_xy_m, vn, ve, i0) >= (
            safe_radius_m
        )  # passing clear at engagement without action: rule 14 asks for none
        if first_turn != "starboard" and not no_risk:
            reasons.append(f"14: first manoeuvre {first_turn or 'none'}, not to starboard")
        if side_of_target != "port":
            reasons.append("14: passed starboard-to-starboard")
    elif sit is Situation.CROSSING_FROM_RIGHT:
        rules.append("15")
        ahead = _crossed_ahead(own_xy_m[i0:], target_xy_m[i0:], vn, ve, mode_radius_m)
        if ahead is not None:
            reasons.append(f"15: crossed {ahead:.0f} m ahead of the target")
        # passing clear at engagement (straight lines at least R_s apart): no risk of
        # collision, no action to keep out of the way is asked (rule 16 not judged)
        clear = _straight_cpa(t_s, own_xy_m, target_xy_m, vn, ve, i0) >= safe_radius_m
        if not alone and not clear:
            relieved.append("16")
        elif alone and not clear:
            rules.append("16")
            if abs(max_change) < APPARENT_DEG:
                reasons.append(f"16: largest course change {abs(max_change):.0f} deg, not apparent")
            if first_range is None or first_range < 0.5 * (safe_radius_m + mode_radius_m):
                reasons.append("16: action not early (after halfway from R_m to R_s)")
    elif sit in (Situation.CROSSING_FROM_LEFT, Situation.OVERTAKEN):
        (rules if alone else relieved).append("17")
        early = first_range is not None and first_range > action_radius_m + RANGE_TOLERANCE_M
        if alone and early:
            reasons.append(
                f"17: manoeuvred at {first_range:.0f} m, before action was required "
                f"({action_radius_m:.0f} m)"
            )
        if alone and sit is Situation.CROSSING_FROM_LEFT and first_turn == "port":
            reasons.append("17: turned to port for a ship on the own port side")
    elif sit is Situation.OVERTAKING:
        rules.append("13")
    return TargetJudgement(
        name,
        sit.value,
        float(t_s[i0]),
        not reasons,
        tuple(reasons),
        tuple(rules),
        tuple(relieved),
        first_turn,
        first_range,
        max_change,
        float(rng[i_cpa]),
        float(t_s[i_cpa]),
        passed_on,
        side_of_target,
        float(t_s[i_ref]),
    )


def _turn_stopped(
    t_s: np.ndarray, psi_rad: np.ndarray, psi_des_rad: np.ndarray | None, i0: int, i_end: int
) -> int:
    """The step the course changes are measured from: ``i0``, or, when the own ship was
    turning at ``i0`` (heading rate over the step before it at least :data:`TURNING_DEG_S`)
    and the heading commanded at ``i0`` is on the other side of its heading, the first step
    after it where the heading's rate changes sign, if that comes within
    :data:`TURN_SETTLE_S` and by ``i_end``."""
    if psi_des_rad is None or i0 < 1 or i_end <= i0:
        return i0
    rate = math.degrees(angle_diff(psi_rad[i0], psi_rad[i0 - 1])) / float(t_s[i0] - t_s[i0 - 1])
    command = math.degrees(angle_diff(psi_des_rad[i0], psi_rad[i0]))
    if abs(rate) < TURNING_DEG_S or not command * rate < 0.0:  # not turning, or not countered
        return i0
    last = min(i_end, int(np.searchsorted(t_s, t_s[i0] + TURN_SETTLE_S, side="right")) - 1)
    step = _wrap_deg(psi_rad[i0 + 1 : last + 1] - psi_rad[i0:last]) * math.copysign(1.0, rate)
    stopped = np.flatnonzero(step <= 0.0)
    return i0 + int(stopped[0]) if len(stopped) else i0


def _side(own_xy: np.ndarray, psi: float, target_xy: np.ndarray) -> str:
    d = target_xy - own_xy
    bearing = math.remainder(math.atan2(float(d[1]), float(d[0])) - float(psi), 2.0 * math.pi)
    return "starboard" if bearing > 0.0 else "port"


def _straight_cpa(
    t_s: np.ndarray, own_xy: np.ndarray, target_xy: np.ndarray, vn: float, ve: float, i0: int
) -> float:
    """Closest approach [m] of the two straight lines from step ``i0`` (the own velocity over
    ground from the step after it; the range at ``i0`` if there is none or the ships open)."""
    r = target_xy[i0] - own_xy[i0]
    if i0 + 1 >= len(t_s):
        return float(np.hypot(r[0], r[1]))
    own_v = (own_xy[i0 + 1] - own_xy[i0]) / float(t_s[i0 + 1] - t_s[i0])
    v = np.array([vn, ve]) - own_v
    vv = float(v @ v)
    tcpa = -float(r @ v) / vv if vv > 0.0 else 0.0
    closest = r + max(tcpa, 0.0) * v
    return float(np.hypot(closest[0], closest[1]))


def _passing_side(
    own_xy: np.ndarray, target_xy: np.ndarray, vn: float, ve: float, i0: int, i_cpa: int
) -> str:
    """The side of the target's course line the own ship is on when it first comes abeam of
    the target from ahead after step ``i0`` (if it never does: where it came nearest to
    abeam; a still target: its north line; ``i_cpa`` for a run with one step after ``i0``)."""
    speed = math.hypot(vn, ve)
    cn, ce = (vn / speed, ve / speed) if speed > 0.0 else (1.0, 0.0)
    rel = own_xy[i0:] - target_xy[i0:]
    along = rel[:, 0] * cn + rel[:, 1] * ce  # > 0: ahead of the target
    across = rel[:, 0] * ce - rel[:, 1] * cn  # > 0: on the target's port side
    abeam = np.flatnonzero((along[:-1] > 0.0) & (along[1:] <= 0.0))
    if len(abeam):
        k = int(abeam[0]) + 1
    elif len(along) > 1:
        k = int(np.argmin(np.abs(along)))
    else:
        k = i_cpa - i0
    return "port" if across[k] > 0.0 else "starboard"


def _crossed_ahead(
    own_xy: np.ndarray, target_xy: np.ndarray, vn: float, ve: float, within_m: float
) -> float | None:
    """Distance ahead of the target [m] at which the own ship crossed its track (None: not
    less than ``within_m`` ahead, or never crossed)."""
    speed = math.hypot(vn, ve)
    if speed == 0.0:
        return None
    cn, ce = vn / speed, ve / speed
    rel = own_xy - target_xy
    across = rel[:, 0] * ce - rel[:, 1] * cn
    along = rel[:, 0] * cn + rel[:, 1] * ce
    flips = np.flatnonzero(np.sign(across[1:]) != np.sign(across[:-1]))
    ahead = [float(along[i]) for i in flips if 0.0 < along[i] < within_m]
    return min(ahead) if ahead else None
