"""A 1 m/s current in 32 directions, both turn directions (docs/vessel.md).

The Gunnerus encounters with an island (Munkholmen, centre 50 m to port or to starboard of
the path: the less sharp turn is then clockwise or counter-clockwise) and a head-on ship
(1 m/s), with the derived defaults and the COLREGs extension (``--paper``: the built-ins'
own parameters and the paper's law). Prints one JSON summary per case.

    python docs/scripts/vessel_currents.py --current 1.0 --headings 32
"""

from __future__ import annotations

import argparse
import json

from setbased.scenarios import load_scenario
from setbased.sim.vessel import compute_metrics, simulate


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
        worst, bad, lams = float("inf"), 0, set()
        for i in range(a.headings):
            d = json.loads(json.dumps(data))
            d["current"] = {"speed_mps": a.current, "direction_deg": 360.0 * i / a.headings}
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
        }
        print(json.dumps(summary), flush=True)  # noqa: T201 (a script)


if __name__ == "__main__":
    main()
