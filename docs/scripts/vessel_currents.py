"""A 1 m/s current in 32 directions, both turn directions (docs/vessel.md).

The Gunnerus encounters with an island (Munkholmen, centre 50 m to port or to starboard of
the path: the less sharp turn is then clockwise or counter-clockwise) and a head-on ship
(1 m/s), with the derived defaults and the COLREGs extension (``--paper``: the built-ins'
own parameters and the paper's law). With the derived defaults a target's ``R_m`` is raised
to the smallest margin the scenario demands in that current (the built-in's 800 m is 6 m
short with a 1 m/s current since the Gunnerus turning ability is its course's,
2026-12-21); ``raised_mode_radius_m`` reports it. Prints one JSON summary per case.

    python docs/scripts/vessel_currents.py --current 1.0 --headings 32
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from setbased.scenarios import load_scenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.vessel import compute_metrics, simulate
from setbased.vessel.derived import min_mode_margin_m


def raise_mode_radius(d: dict[str, Any]) -> float | None:
    """Raise each target's ``R_m`` in ``d`` to the derived minimum (in place); the largest
    ``R_m`` so set, or None when none needed it."""
    free = VesselScenario.model_validate({**d, "targets": []})
    ground = free.speed_mps + free.current.speed_mps
    raised = None
    for t in d.get("targets", []):
        need = min_mode_margin_m(
            speed_mps=ground,
            target_speed_mps=float(t["speed_mps"]),
            turning=free.turning(),
            lookahead_oa_m=free.lookahead_oa,
        )
        low = t["safe_radius_m"] + math.ceil(need)
        if t["mode_radius_m"] < low:
            t["mode_radius_m"] = float(low)
            raised = max(raised or 0.0, float(low))
    return raised


def cases(paper: bool) -> dict[str, dict]:
    out = {}
    for name, base in (("island", "gunnerus-munkholmen"), ("head-on", "gunnerus-head-on")):
        data = load_scenario(base).model_dump(exclude_none=True)
        data["duration_s"] = 2400.0
        if not paper:
            for key in ("rules", "approach", "min_dwell_s", "lookahead_pf_m", "lookahead_oa_m"):
                data.pop(key, None)
        for side in (1.0, -1.0):
            d = json.loads(json.dumps(data))
            items = d.get("islands") or d["targets"]
            key = "center_m" if d.get("islands") else "position_m"
            items[0][key][0] = side * abs(items[0][key][0]) if items[0][key][0] else side * 50.0
            out[f"{name}, offset {'north' if side > 0 else 'south'}"] = d
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--current", type=float, default=1.0)
    p.add_argument("--headings", type=int, default=32)
    p.add_argument("--paper", action="store_true")
    a = p.parse_args()
    from setbased.scenarios import parse_scenario

    for label, data in cases(a.paper).items():
        worst, bad, lams, raised = float("inf"), 0, set(), None
        for i in range(a.headings):
            d = json.loads(json.dumps(data))
            d["current"] = {"speed_mps": a.current, "direction_deg": 360.0 * i / a.headings}
            if not a.paper:
                raised = raise_mode_radius(d) or raised
            m = compute_metrics(simulate(parse_scenario(d)))
            worst = min(worst, m["min_clearance_m"])
            bad += m["safe_set_violations"] > 0
            lams.update(o["direction"] for o in m["obstacles"] if o["direction"] is not None)
        summary = {
            "case": label,
            "runs": a.headings,
            "runs_with_violations": bad,
            "worst_min_clearance_m": round(worst, 2),
            "directions": sorted(lams),
            "raised_mode_radius_m": raised,
        }
        print(json.dumps(summary), flush=True)  # noqa: T201 (a script)


if __name__ == "__main__":
    main()
