"""Scenario dictionaries for tests (NED, metres)."""

from __future__ import annotations

import copy
import math
from typing import Any

BASE: dict[str, Any] = {
    "platform": "vessel",
    "name": "test",
    "description": "test scenario",
    "vessel_model": "kinematic",
    "rules": "paper",
    "speed_mps": 3.0,
    "duration_s": 900.0,
    "lookahead_pf_m": 100.0,
    "lookahead_oa_m": 60.0,
    "kinematic": {"heading_time_constant_s": 1.0, "max_yaw_rate_deg_s": 20.0},
    "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [0.0, 2500.0]},
}


def scenario(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    data.update(changes)
    return data


def found_with(model: str) -> dict[str, float] | None:
    """The turning ability the regression seeds of the COLREGs extension were found with.

    Until 2026-12-21 the Gunnerus defaults were derived from its heading autopilot (6 deg/s,
    ``1 / k_psi + 1 / k_r = 7.9 s``) at every speed; the course-over-ground response it now
    uses gives other margins, hence other random geometries. The seeds' tests pin the old
    value (scenario field ``turning_ability``) so that each still exercises the case it was
    built from; the kinematic model's turning ability did not change (None).
    """
    if model != "gunnerus":
        return None
    from setbased.platforms.vessel import AutopilotGains

    g = AutopilotGains()
    return {
        "max_yaw_rate_deg_s": math.degrees(g.max_yaw_rate_radps),
        "lag_s": 1.0 / g.heading_gain_radps + 1.0 / g.yaw_rate_gain_radps,
    }
