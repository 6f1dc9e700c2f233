"""The standard COLREGs encounter types as vessel scenarios (our own generator).

The own ship follows a straight path due north from the origin at ``speed_mps``. One target
ship moves at constant course and speed; it is placed so that, without avoidance, the
straight-line closest point of approach (CPA) happens ``tcpa_s`` after the start with a miss
distance ``dcpa_m`` (signed: positive puts the target's CPA position east of the own ship's
for head-on and overtaking, i.e. to starboard, and north of it, i.e. ahead, for crossings).
The target's course relative to the own course is drawn from the encounter
type's sector:

| encounter | target course (deg, own course 0) | target speed |
| --- | --- | --- |
| head-on | 180 +- ``course_jitter_deg`` (at most 5) | ``target_speed_ratio`` x own (*) |
| crossing-give-way | 270 +- 40 (target from starboard, heading west) | ratio x own |
| crossing-stand-on | 90 +- 40 (target from port, heading east) | ratio x own |
| overtaking | 0 +- 10 (the own ship catches up) | 0.3-0.6 x own |
| overtaken | 0 +- 10 (a faster ship from astern) | ``overtaken_speed_ratio`` x own |

(*) capped at 94 % of the own worst-case ground speed ``speed_mps - current_speed_mps``.

``overtaken`` is the one type with a target faster than the own ship: a vessel scenario accepts
such a target only overtaking from astern and evaded by the COLREGs rules
(``setbased.vessel.rules`` item 13; ``docs/vessel.md``, "Faster ships"), so its ``R_m`` is
raised to at least the evasion action radius. Each generated encounter is classified at its
start with the Woerner/Minne sectors of ``setbased.mobile.colregs`` and the class is stored
(``start_situation``); the draw is repeated (up to 50 times) until the class matches the type
asked for.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.scenarios.vessel import (
    CurrentConfig,
    KinematicConfig,
    StraightPathConfig,
    TargetConfig,
    VesselScenario,
)
from setbased.vessel.derived import evasion_action_radius_m, min_mode_margin_m

__all__ = ["ENCOUNTERS", "classify", "standard_encounter"]

#: Encounter types this generator can build (the standard COLREGs types).
ENCOUNTERS = ("head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken")
#: Every standard type.
ALL_ENCOUNTERS = ENCOUNTERS


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def classify(
    own_xy: tuple[float, float],
    own_course_deg: float,
    own_speed: float,
    tgt_xy: tuple[float, float],
    tgt_course_deg: float,
    tgt_speed: float,
) -> str:
    """Woerner/Minne situation (``setbased.mobile.colregs``) of the own ship w.r.t. one target.

    Returns one of :data:`ALL_ENCOUNTERS` or ``"none"``.
    """
    dn, de = tgt_xy[0] - own_xy[0], tgt_xy[1] - own_xy[1]
    beta = _wrap_deg(math.degrees(math.atan2(de, dn)) - own_course_deg)  # target from own
    alpha = _wrap_deg(math.degrees(math.atan2(-de, -dn)) - tgt_course_deg)  # own from target
    beta360 = beta % 360.0
    alpha360 = alpha % 360.0
    if abs(beta) < 13.0 and abs(alpha) < 13.0:
        return "head-on"
    if 112.5 < beta360 < 247.5 and abs(alpha) < 45.0 and own_speed < tgt_speed:
        return "overtaken"
    if 112.5 < alpha360 < 247.5 and abs(beta) < 45.0 and own_speed > tgt_speed:
        return "overtaking"
    if 0.0 < beta < 112.5 and -112.5 < alpha < 10.0:
        return "crossing-give-way"
    if 0.0 < alpha < 112.5 and -112.5 < beta < 10.0:
        return "crossing-stand-on"
    return "none"


def standard_encounter(
    rng: np.random.Generator,
    p: dict[str, Any],
    *,
    name: str,
    placed: dict[str, Any] | None = None,
) -> tuple[VesselScenario, dict[str, Any]]:
    """One encounter of type ``p["encounter"]`` (see the module docstring).

    Args:
        rng: The run's generator.
        p: Drawn parameters: ``encounter``, ``speed_mps``, ``target_speed_ratio``,
            ``overtaken_speed_ratio``,
            ``dcpa_m``, ``tcpa_s``, ``course_jitter_deg``, ``current_speed_mps``,
            ``current_direction_deg``, ``vessel_model``, ``safe_radius_m``,
            ``mode_radius_m``, ``dt_s``.
        name: Scenario name.
        placed: The target placed by another generator (``target_course_deg``,
            ``target_speed_mps``, ``target_start_north_m``, ``target_start_east_m``,
            ``start_situation``, ``tcpa_generated_s``, e.g. from
            :func:`setbased.campaign.trafficgen.trafficgen_encounter`), or None: our own.

    Returns:
        The scenario and the derived parameters (target course, speed, start position,
        start situation; with ``placed``, its keys too).

    Raises:
        InvalidParameterError: an unknown type, or no draw matched the type.
    """
    kind = str(p["encounter"])
    if kind not in ENCOUNTERS:
        raise InvalidParameterError("parameters.encounter", kind, f"not one of {ENCOUNTERS}")
    u = float(p["speed_mps"])
    # the scenario schema's limit: targets below 95 % of the own worst-case ground speed
    top = 0.94 * (u - float(p["current_speed_mps"]))
    tcpa, dcpa = float(p["tcpa_s"]), float(p["dcpa_m"])
    jitter = min(float(p["course_jitter_deg"]), 5.0)
    extra = dict(placed or {})
    if extra:  # placed by another generator (trafficgen)
        course, speed = extra["target_course_deg"], extra["target_speed_mps"]
        start_xy = (extra["target_start_north_m"], extra["target_start_east_m"])
        sit = extra["start_situation"]
        tcpa = max(extra["tcpa_generated_s"], 0.0)
    if not extra:
        for _ in range(50):
            if kind == "head-on":
                course = 180.0 + float(rng.uniform(-jitter, jitter))
                speed = float(p["target_speed_ratio"]) * u
            elif kind == "crossing-give-way":
                course = 270.0 + float(rng.uniform(-40.0, 40.0))
                speed = float(p["target_speed_ratio"]) * u
            elif kind == "crossing-stand-on":
                course = 90.0 + float(rng.uniform(-40.0, 40.0))
                speed = float(p["target_speed_ratio"]) * u
            elif kind == "overtaking":
                course = float(rng.uniform(-10.0, 10.0))
                speed = float(rng.uniform(0.3, 0.6)) * u
            else:  # overtaken: the one faster target (module docstring)
                course = float(rng.uniform(-10.0, 10.0))
                speed = float(p["overtaken_speed_ratio"]) * u
            if kind != "overtaken":
                speed = min(speed, top)
            c = math.radians(course)
            vt = np.array([speed * math.cos(c), speed * math.sin(c)])
            vo = np.array([u, 0.0])
            rel = vt - vo  # target velocity relative to the own ship
            perp = np.array([-rel[1], rel[0]]) / max(float(np.hypot(*rel)), 1e-9)
            axis = 0 if kind.startswith("crossing") else 1  # positive dcpa: ahead / starboard
            if perp[axis] < 0.0:
                perp = -perp
            cpa_own = vo * tcpa
            cpa_tgt = cpa_own + dcpa * perp
            start = cpa_tgt - vt * tcpa
            start_xy = (float(start[0]), float(start[1]))
            sit = classify((0.0, 0.0), 0.0, u, start_xy, course, speed)
            if sit == kind:
                break
        else:
            raise InvalidParameterError(
                "parameters", dict(p), f"no {kind} geometry found for these parameters"
            )
    duration = 2.0 * tcpa + 300.0
    length = u * duration
    rs, rm = float(p["safe_radius_m"]), float(p["mode_radius_m"])
    common: dict[str, Any] = {
        "platform": "vessel",
        "name": name,
        "description": f"generated {kind} encounter",
        "vessel_model": p["vessel_model"],
        "kinematic": KinematicConfig(),
        "speed_mps": u,
        "dt_s": float(p["dt_s"]),
        "duration_s": duration,
        "path": StraightPathConfig(kind="straight", start_m=[0.0, 0.0], end_m=[length, 0.0]),
        "current": CurrentConfig(
            speed_mps=float(p["current_speed_mps"]),
            direction_deg=float(p["current_direction_deg"]),
        ),
    }
    # R_m is raised to the derived minimum the vessel schema demands (docs/vessel.md): a
    # drawn R_m that cannot keep R_s at this speed would be refused, not run
    free = VesselScenario(**common)
    need = min_mode_margin_m(
        speed_mps=u + float(p["current_speed_mps"]),
        target_speed_mps=speed,
        turning=free.turning(),
        lookahead_oa_m=free.lookahead_oa,
    )
    rm = max(rm, rs + math.ceil(need) + 1.0)
    if kind == "overtaken":  # the evasion action radius of a faster ship (module docstring)
        evade = evasion_action_radius_m(
            safe_radius_m=rs,
            speed_mps=u - float(p["current_speed_mps"]),
            target_speed_mps=speed,
            turning=free.turning(),
        )
        rm = max(rm, math.ceil(evade) + 1.0)
    scenario = VesselScenario(
        **common,
        targets=[
            TargetConfig(
                name="target",
                safe_radius_m=rs,
                mode_radius_m=rm,
                position_m=[start_xy[0], start_xy[1]],
                course_deg=course,
                speed_mps=speed,
            )
        ],
    )
    derived = {
        **extra,
        "target_course_deg": course,
        "target_speed_mps": speed,
        "target_start_north_m": start_xy[0],
        "target_start_east_m": start_xy[1],
        "start_situation": sit,
        "mode_radius_used_m": rm,
    }
    return scenario, derived
