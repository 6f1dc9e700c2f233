"""Seeded random multi-ship encounters (for campaigns and docs/scripts/vessel_encounters.py).

:func:`random_encounter` draws an encounter: the own ship on a
straight northbound path at ``speed_mps``; each of ``n_targets`` target ships crosses the
own ship's planned track with a random course (uniform over 360 deg), a random speed
(uniform in 10-80 % of the own speed) and a random miss distance (uniform within
``+-R_s / 2`` of a collision) at a random time, starting outside its ``R_m``. ``R_s = 500 m``;
the look-aheads are the derived defaults and ``R_m = R_s + 1.25 m`` with ``m`` the smallest
safe margin (:mod:`setbased.vessel.derived`). The guidance is the COLREGs extension
(``rules = "colregs"``, ``approach = "hold-distance"``, 10 s minimum dwell).

:func:`in_random_current` puts such an encounter in a constant current of random speed
(0.2 m/s to a quarter of the own speed) and direction (uniform over 360 deg), the family of
``docs/scripts/vessel_encounters.py --current``; :func:`current_family_encounter` is seed
``s`` of that family (``2 + s % 2`` targets, the current seeded by ``10000 + s``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.vessel.derived import derive, min_mode_margin_m

if TYPE_CHECKING:
    from setbased.scenarios.vessel import VesselScenario

__all__ = ["SAFE_RADIUS_M", "current_family_encounter", "in_random_current", "random_encounter"]

#: ``R_s`` of every target [m].
SAFE_RADIUS_M = 500.0
#: ``R_m - R_s`` in units of the derived smallest margin.
MARGIN_FACTOR = 1.25
#: Control period of the generated scenarios [s].
DT_S = 0.2
_MAX_TRIES = 1000


def random_encounter(
    rng: np.random.Generator,
    *,
    n_targets: int,
    speed_mps: float,
    model: str,
    turning_ability: dict[str, float] | None = None,
) -> tuple[VesselScenario, dict[str, float | int | str]]:
    """One random encounter (module docstring).

    Args:
        rng: The random generator (the only source of randomness).
        n_targets: Number of target ships, at least 1.
        speed_mps: Own speed [m/s].
        model: ``"gunnerus"`` or ``"kinematic"``.
        turning_ability: The scenario field ``turning_ability`` (``max_yaw_rate_deg_s``,
            ``lag_s``) instead of the model's turning ability; the margins, look-aheads and
            hence the geometry follow it (None: the model's).

    Returns:
        The validated scenario and every generated parameter (flat, for a table row).
    """
    from setbased.scenarios.vessel import VesselScenario

    if n_targets < 1:
        raise InvalidParameterError("n_targets", n_targets, "must be at least 1")
    if model not in ("gunnerus", "kinematic"):
        raise InvalidParameterError("model", model, "must be 'gunnerus' or 'kinematic'")
    base: dict[str, Any] = {
        "platform": "vessel",
        "name": "random-encounter",
        "vessel_model": model,
        "speed_mps": speed_mps,
        "dt_s": DT_S,
        "rules": "colregs",
        "approach": "hold-distance",
        "min_dwell_s": 10.0,
        "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [1.0, 0.0]},
    }
    if turning_ability is not None:
        base["turning_ability"] = dict(turning_ability)
    probe = VesselScenario.model_validate(base)
    turning = probe.turning()
    lookahead = derive(speed_mps, turning)
    row: dict[str, float | int | str] = {
        "model": model,
        "speed_mps": float(speed_mps),
        "n_targets": n_targets,
        "safe_radius_m": SAFE_RADIUS_M,
        "lookahead_oa_m": lookahead.lookahead_oa_m,
        "lookahead_pf_m": lookahead.lookahead_pf_m,
    }
    targets: list[dict[str, Any]] = []
    radii: list[float] = []
    latest = 0.0
    for i in range(n_targets):
        for _ in range(_MAX_TRIES):
            course = float(rng.uniform(0.0, 360.0))
            u_o = float(rng.uniform(0.1, 0.8)) * speed_mps
            miss = float(rng.uniform(-0.5, 0.5)) * SAFE_RADIUS_M
            lead = float(rng.uniform(300.0, 1500.0))
            c = math.radians(course)
            v_t = np.array([u_o * math.cos(c), u_o * math.sin(c)])
            w = float(np.hypot(speed_mps - v_t[0], -v_t[1]))  # closing speed
            margin = min_mode_margin_m(
                speed_mps=speed_mps,
                target_speed_mps=u_o,
                turning=turning,
                lookahead_oa_m=lookahead.lookahead_oa_m,
            )
            r_m = SAFE_RADIUS_M + math.ceil(MARGIN_FACTOR * margin)
            if w < 0.5:
                continue
            t_c = (r_m + lead) / w
            if t_c > 3600.0:
                continue
            conflict = np.array([speed_mps * t_c, 0.0])
            # perpendicular miss offset (to the relative velocity)
            rel = np.array([speed_mps, 0.0]) - v_t
            normal = np.array([-rel[1], rel[0]]) / w
            start = conflict + miss * normal - v_t * t_c
            if float(np.hypot(*start)) > r_m + 100.0:
                break
        else:  # pragma: no cover - the ranges above always admit an encounter
            raise InvalidParameterError("rng", rng, "no admissible encounter found")
        latest = max(latest, t_c)
        radii.append(float(r_m))
        targets.append(
            {
                "name": f"t{i}",
                "position_m": [float(start[0]), float(start[1])],
                "course_deg": course,
                "speed_mps": u_o,
                "safe_radius_m": SAFE_RADIUS_M,
                "mode_radius_m": float(r_m),
            }
        )
        row.update(
            {
                f"t{i}_course_deg": course,
                f"t{i}_speed_mps": u_o,
                f"t{i}_miss_m": miss,
                f"t{i}_conflict_time_s": t_c,
                f"t{i}_north_m": float(start[0]),
                f"t{i}_east_m": float(start[1]),
                f"t{i}_mode_radius_m": float(r_m),
            }
        )
    length = speed_mps * latest + 2.0 * max(radii) + 1000.0
    duration = round(2.5 * length / speed_mps)
    base.update(
        path={"kind": "straight", "start_m": [0.0, 0.0], "end_m": [length, 0.0]},
        duration_s=float(duration),
        targets=targets,
    )
    row.update(path_length_m=length, duration_s=float(duration))
    return VesselScenario.model_validate(base), row


def in_random_current(scenario: VesselScenario, rng: np.random.Generator) -> VesselScenario:
    """``scenario`` in a constant current drawn from ``rng`` (module docstring).

    Raises:
        pydantic.ValidationError: the scenario's validation refuses it in that current (a
            target no longer slower than 95 % of the own worst-case ground speed).
    """
    from setbased.scenarios.vessel import VesselScenario

    data = scenario.model_dump()
    data["current"] = {
        "speed_mps": float(rng.uniform(0.2, 0.25 * scenario.speed_mps)),
        "direction_deg": float(rng.uniform(0.0, 360.0)),
    }
    return VesselScenario.model_validate(data)


def current_family_encounter(
    seed: int, *, speed_mps: float, model: str, turning_ability: dict[str, float] | None = None
) -> tuple[VesselScenario, dict[str, float | int | str]]:
    """Seed ``seed`` of the multi-ship current family (module docstring): the scenario and
    every generated parameter, the current's included (``turning_ability``: as in
    :func:`random_encounter`).

    Raises:
        pydantic.ValidationError: the encounter is refused in its current (see
            :func:`in_random_current`).
    """
    scenario, row = random_encounter(
        np.random.default_rng(seed),
        n_targets=2 + seed % 2,
        speed_mps=speed_mps,
        model=model,
        turning_ability=turning_ability,
    )
    scenario = in_random_current(scenario, np.random.default_rng(10_000 + seed))
    row.update(
        current_speed_mps=scenario.current.speed_mps,
        current_direction_deg=scenario.current.direction_deg,
    )
    return scenario, row
