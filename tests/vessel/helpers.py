"""Scenario dictionaries for tests (NED, metres)."""

from __future__ import annotations

import copy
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
