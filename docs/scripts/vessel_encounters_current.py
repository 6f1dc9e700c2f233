"""Multi-ship random encounters in a current (docs/vessel.md, "Random encounters").

Seeds 0..N-1 of :func:`setbased.vessel.encounters.random_encounter` with 2 or 3 target ships
(``2 + seed % 2``), each given a constant current of 0.2 m/s to a quarter of the own speed in
a uniform direction (:func:`~setbased.vessel.encounters.in_random_current`, seeded by
``10000 + seed``); encounters the schema refuses in that current
(a target no longer slower than 95 % of the own worst-case ground speed) are counted and
skipped. Runs them on the compiled batch simulator and prints one JSON summary.

    python docs/scripts/vessel_encounters_current.py --speed 4 --model gunnerus --runs 300
    python docs/scripts/vessel_encounters_current.py --speed 10 --model kinematic --runs 300
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from setbased.errors import SetbasedError
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.vessel import compute_metrics
from setbased.sim.vessel_batch import simulate_batch
from setbased.vessel.encounters import in_random_current, random_encounter


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=4.0)
    parser.add_argument("--model", choices=["gunnerus", "kinematic"], default="gunnerus")
    parser.add_argument("--runs", type=int, default=300)
    args = parser.parse_args()
    made: list[tuple[int, VesselScenario]] = []
    refused = 0
    for seed in range(args.runs):
        sc, _ = random_encounter(
            np.random.default_rng(seed), n_targets=2 + seed % 2, speed_mps=args.speed,
            model=args.model,
        )  # fmt: skip
        try:
            made.append((seed, in_random_current(sc, np.random.default_rng(10_000 + seed))))
        except (ValueError, SetbasedError):
            refused += 1
    violations, worst, short = [], float("inf"), 0
    for (seed, _), result in zip(made, simulate_batch([sc for _, sc in made])):
        m = compute_metrics(result)
        worst = min(worst, m["min_clearance_m"])
        if m["safe_set_violations"] > 0:
            violations.append([seed, round(m["min_clearance_m"], 1)])
        dwell = m["shortest_dwell_s"]
        short += dwell is not None and dwell == dwell and dwell <= 0.3 + 1e-9
    summary = {
        "runs": len(made),
        "refused_in_the_current": refused,
        "runs_with_violations": violations,
        "worst_min_clearance_m": round(worst, 1),
        "runs_with_a_stay_of_0.3_s_or_less": short,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
