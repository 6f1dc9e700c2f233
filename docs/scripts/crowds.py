"""Random arena crowds and dense open-plane crowds: safety, arrival and cost.

    python docs/scripts/crowds.py arena --runs 300 --out docs/crowds-arena.json
    python docs/scripts/crowds.py dense --agents 1000 --out docs/crowds-dense.json

``arena``: seeds 0 .. runs-1; run k draws N = 2 + k % 11 agents, preset ``paper`` for even k
and ``gternal`` for odd k, velocities ``planned`` for k % 4 < 2 else ``measured``
(:func:`setbased.unicycle.crowds.random_arena_crowd` with ``default_rng(k)``), and simulates
it with the crowd extension on (``--paper`` also runs the paper's method on the same crowds).
Each run ends when every agent has arrived or at the stated time limit. Prints a markdown
table and writes one JSON row per run.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from setbased.unicycle.crowds import random_arena_crowd
from setbased.unicycle.setup import build
from setbased.sim.unicycle import robotarium_verdict, simulate_setup


def arena_row(seed: int, *, crowd: bool) -> dict[str, object]:
    n = 2 + seed % 11
    preset = "paper" if seed % 2 == 0 else "gternal"
    velocities = "planned" if seed % 4 < 2 else "measured"
    scenario, params = random_arena_crowd(
        np.random.default_rng(seed), n_agents=n, preset=preset, velocities=velocities, crowd=crowd
    )
    setup = build(scenario)
    result = simulate_setup(setup, stop_when_arrived=True)
    verdict = robotarium_verdict(result)
    arrived = result.arrived
    first = np.where(arrived.any(axis=0), np.argmax(arrived, axis=0), -1)
    all_arrived = bool(arrived[-1].all())
    steps_xy = np.diff(result.poses[:, :2], axis=0)
    travelled = np.hypot(steps_xy[:, 0], steps_xy[:, 1]).sum(axis=0)
    r_s = setup.params.safe_radius_m
    return {
        "seed": seed,
        **params,
        "crowd": crowd,
        "safe_radius_m": r_s,
        "min_pair_distance_m": float(result.min_pair_distance_m.min()),
        "safe_set_violations": int(np.count_nonzero(result.min_pair_distance_m < r_s)),
        "collision_pair_steps": verdict.collision_pair_steps,
        "boundary_steps": verdict.boundary_steps,
        "actuator_warnings": verdict.actuator_warnings,
        "all_arrived": all_arrived,
        "arrival_time_s": float(arrived.shape[0] * setup.preset.robot.dt_s)
        if all_arrived
        else math.nan,
        "arrival_time_max_agent_s": float(first.max() * setup.preset.robot.dt_s)
        if all_arrived
        else math.nan,
        "path_length_ratio": float(np.mean(travelled) / params["path_length_mean_m"]),
        "controller_us_per_step": float(np.median(result.controller_time_s) * 1e6),
    }


def summarize(rows: list[dict[str, object]]) -> str:
    def band(n: int) -> str:
        return "2-4" if n <= 4 else "5-8" if n <= 8 else "9-12"

    groups: dict[tuple[str, str, bool], list[dict[str, object]]] = {}
    for r in rows:
        groups.setdefault(
            (str(r["preset"]), band(int(r["n_agents"])), bool(r["crowd"])), []
        ).append(r)
    lines = [
        "| method | preset | N | runs | no R_s violation | Robotarium accepted | all arrived | "
        "arrival time median / max [s] | time limit max [s] | path length / nominal | "
        "closest pair min [m] | controller us/step median |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (preset, nb, crowd), rs in sorted(
        groups.items(), key=lambda kv: (not kv[0][2], kv[0][0], kv[0][1])
    ):
        ok = sum(int(r["safe_set_violations"]) == 0 for r in rs)
        acc = sum(int(r["collision_pair_steps"]) == 0 and int(r["boundary_steps"]) == 0 for r in rs)
        arr = [r for r in rs if r["all_arrived"]]
        times = [float(r["arrival_time_s"]) for r in arr]
        lines.append(
            f"| {'crowd' if crowd else 'paper'} | {preset} | {nb} | {len(rs)} | {ok} | {acc} "
            f"| {len(arr)} | "
            + (f"{statistics.median(times):.1f} / {max(times):.1f}" if times else "-")
            + f" | {max(float(r['time_limit_s']) for r in rs):.0f}"
            + f" | {statistics.median(float(r['path_length_ratio']) for r in rs):.2f}"
            + f" | {min(float(r['min_pair_distance_m']) for r in rs):.3f}"
            + f" | {statistics.median(float(r['controller_us_per_step']) for r in rs):.0f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("arena")
    a.add_argument("--runs", type=int, default=300)
    a.add_argument("--first", type=int, default=0)
    a.add_argument("--paper", action="store_true", help="also the paper's method")
    a.add_argument("--paper-only", action="store_true", help="only the paper's method")
    a.add_argument("--out", type=Path)
    a.add_argument("--only", choices=["paper", "gternal"], help="one preset only")
    m = sub.add_parser("merge", help="print the table of several JSON outputs")
    m.add_argument("files", nargs="+", type=Path)
    args = parser.parse_args(argv)
    if args.cmd == "merge":
        merged = [row for f in args.files for row in json.loads(f.read_text())]
        sys.stdout.write(summarize(merged) + "\n")
        return 0
    rows = []
    t0 = time.perf_counter()
    for seed in range(args.first, args.first + args.runs):
        if args.only and ("paper" if seed % 2 == 0 else "gternal") != args.only:
            continue
        methods = (False,) if args.paper_only else (True, False) if args.paper else (True,)
        for crowd in methods:
            rows.append(arena_row(seed, crowd=crowd))
    sys.stdout.write(summarize(rows) + "\n")
    sys.stderr.write(f"({time.perf_counter() - t0:.0f} s)\n")
    if args.out:
        args.out.write_text(json.dumps(rows, indent=0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
