"""Seeded random encounters with 1-3 target ships (docs/vessel.md).

Runs ``--runs`` encounters from :func:`setbased.vessel.encounters.random_encounter` (seed =
run index; 1, 2, 3 targets in turn) at one speed and model, with the derived defaults and the
COLREGs extension (or ``--paper`` for the paper's law on the same encounters), and writes

* ``<out>/<tag>.csv``: one row per run (every generated parameter, the metrics and the
  COLREGs verdicts per target),
* ``<out>/<tag>.json``: the summary (violations, worst clearance, verdicts by encounter type,
  stand-on first turns to port, including those relieved by another ship),
* ``<out>/<tag>_summary.png`` and ``<out>/<tag>_worst.png`` (the run with the smallest
  clearance, its COLREGs verdicts marked).

    python docs/scripts/vessel_encounters.py --speed 4 --model gunnerus --runs 1000
    python docs/scripts/vessel_encounters.py --speed 10 --model kinematic --runs 1000
    python docs/scripts/vessel_encounters.py --speed 4 --model gunnerus --seeds 35,85 --out /tmp/x

``--batch N`` runs N seeds at a time on the compiled batch simulator (the same results bit
for bit; much faster for the full sets).

The summary lists ``failing_seeds`` per failure (violation, rule, stand-on port turn); rerun
them with ``--seeds`` (the seed alone fixes the encounter).
"""

from __future__ import annotations

import argparse
import collections
import csv
import json
import multiprocessing
from pathlib import Path
from typing import Any

import numpy as np


def _encounter(seed: int, speed: float, model: str, paper: bool) -> tuple[Any, dict[str, Any]]:
    from setbased.vessel.encounters import random_encounter

    sc, row = random_encounter(
        np.random.default_rng(seed), n_targets=1 + seed % 3, speed_mps=speed, model=model
    )
    if paper:
        sc = sc.model_copy(update={"rules": "paper", "approach": "paper", "min_dwell_s": 0.0})
    return sc, row


def one_run(args: tuple[int, float, str, bool]) -> dict[str, Any]:
    from setbased.sim.vessel import compute_metrics, simulate

    seed, speed, model, paper = args
    sc, row = _encounter(seed, speed, model, paper)
    return _row(seed, row, compute_metrics(simulate(sc)))


def batch_runs(args: tuple[list[int], float, str, bool]) -> list[dict[str, Any]]:
    """Several seeds in one compiled batch (``setbased.sim.vessel_batch``, the same results
    bit for bit as ``simulate``: ``tests/vessel/test_batch.py``)."""
    from setbased.sim.vessel import compute_metrics
    from setbased.sim.vessel_batch import simulate_batch

    seeds, speed, model, paper = args
    made = [_encounter(s, speed, model, paper) for s in seeds]
    results = simulate_batch([sc for sc, _ in made])
    return [_row(s, row, compute_metrics(r)) for s, (_, row), r in zip(seeds, made, results)]


def _row(seed: int, row: dict[str, Any], m: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"seed": seed, **row}
    for key in (
        "safe_set_violations",
        "min_clearance_m",
        "mode_switches",
        "shortest_dwell_s",
        "extra_path_length_m",
        "rejoined_path",
        "colregs_passed",
        "colregs_failed",
    ):
        out[key] = m[key]
    for i, j in enumerate(m["colregs"]):
        out[f"t{i}_encounter"] = j["encounter"]
        out[f"t{i}_passed"] = j["passed"]
        out[f"t{i}_first_turn"] = j["first_turn"]
        out[f"t{i}_passed_on"] = j["passed_on"]
        out[f"t{i}_reasons"] = "; ".join(j["reasons"])
        out[f"t{i}_relieved"] = ",".join(j["relieved"])
    return out


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    by_type: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
    stand_on_port = stand_on_port_relieved = 0
    reasons: collections.Counter[str] = collections.Counter()
    failing: dict[str, set[int]] = collections.defaultdict(set)
    for r in rows:
        if r["safe_set_violations"]:
            failing["violation"].add(r["seed"])
        for i in range(r["n_targets"]):
            enc = r[f"t{i}_encounter"]
            by_type[enc]["passed" if r[f"t{i}_passed"] else "failed"] += 1
            for reason in filter(None, r[f"t{i}_reasons"].split("; ")):
                reasons[reason.split(":")[0]] += 1
                failing[f"rule {reason.split(':')[0]}"].add(r["seed"])
            if enc == "crossing-from-left" and r[f"t{i}_first_turn"] == "port":
                if r[f"t{i}_relieved"]:
                    stand_on_port_relieved += 1
                else:
                    stand_on_port += 1
                    failing["stand-on port turn"].add(r["seed"])
    n_t = collections.Counter(r["n_targets"] for r in rows)
    viol_t = collections.Counter(r["n_targets"] for r in rows if r["safe_set_violations"])
    dwell = [r["shortest_dwell_s"] for r in rows if r["shortest_dwell_s"] is not None]
    return {
        "runs": len(rows),
        "runs_with_violations": sum(1 for r in rows if r["safe_set_violations"]),
        "runs_by_targets": dict(sorted(n_t.items())),
        "violations_by_targets": dict(sorted(viol_t.items())),
        "worst_min_clearance_m": min(r["min_clearance_m"] for r in rows),
        "verdicts_by_encounter": {k: dict(v) for k, v in sorted(by_type.items())},
        "failed_rules": dict(reasons),
        "stand_on_first_turn_port": stand_on_port,
        "stand_on_first_turn_port_relieved": stand_on_port_relieved,
        "max_mode_switches": max(r["mode_switches"] for r in rows),
        "shortest_dwell_s": min(dwell) if dwell else None,
        "rejoined_path": sum(1 for r in rows if r["rejoined_path"]),
        "seed_most_switches": max(rows, key=lambda r: r["mode_switches"])["seed"],
        "failing_seeds": {k: sorted(v) for k, v in sorted(failing.items())},
    }


def figures(
    rows: list[dict[str, Any]],
    summary: dict[str, Any],
    out: Path,
    tag: str,
    speed: float,
    model: str,
    paper: bool,
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from setbased.plotting.vessel import plot_map
    from setbased.sim.vessel import simulate
    from setbased.vessel.encounters import random_encounter

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    clear = np.array([r["min_clearance_m"] for r in rows])
    a.hist(clear, bins=40, color="tab:blue")
    a.axvline(0.0, color="tab:red", label="R_s")
    a.set_xlabel("min over time and targets of range - R_s [m]")
    a.set_ylabel("runs")
    a.legend()
    a.set_title(f"{summary['runs']} runs, {summary['runs_with_violations']} with violations")
    kinds = list(summary["verdicts_by_encounter"])
    passed = [summary["verdicts_by_encounter"][k].get("passed", 0) for k in kinds]
    failed = [summary["verdicts_by_encounter"][k].get("failed", 0) for k in kinds]
    b.bar(kinds, passed, color="tab:green", label="passed")
    b.bar(kinds, failed, bottom=passed, color="tab:red", label="failed")
    b.set_ylabel("targets")
    b.tick_params(axis="x", rotation=25)
    b.legend()
    b.set_title("COLREGs verdict per target (type at first engagement)")
    fig.suptitle(f"{model} at {speed:g} m/s, {'paper law' if paper else 'COLREGs extension'}")
    fig.savefig(out / f"{tag}_summary.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    worst = min(rows, key=lambda r: r["min_clearance_m"])
    sc, _ = random_encounter(
        np.random.default_rng(worst["seed"]),
        n_targets=worst["n_targets"],
        speed_mps=speed,
        model=model,
    )
    if paper:
        sc = sc.model_copy(update={"rules": "paper", "approach": "paper", "min_dwell_s": 0.0})
    ax = plot_map(simulate(sc))
    ax.set_title(
        f"{tag}: seed {worst['seed']} (smallest clearance {worst['min_clearance_m']:.1f} m)"
    )
    ax.figure.savefig(out / f"{tag}_worst.png", dpi=110, bbox_inches="tight")
    plt.close(ax.figure)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, required=True)
    p.add_argument("--model", choices=("gunnerus", "kinematic"), required=True)
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument(
        "--seeds",
        type=lambda text: [int(v) for v in text.split(",")],
        default=None,
        help="run only these seeds (comma-separated; e.g. the failing_seeds of a summary)",
    )
    p.add_argument("--paper", action="store_true", help="the paper's law on the same encounters")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument(
        "--batch",
        type=int,
        default=0,
        help="run this many seeds per compiled batch (setbased.sim.vessel_batch; 0: simulate)",
    )
    p.add_argument(
        "--summarise-only",
        action="store_true",
        help="summarise the runs already in <tag>.jsonl (written as the runs finish)",
    )
    p.add_argument("--out", type=Path, default=Path("docs/figures"))
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    tag = f"encounters_{a.model}_{a.speed:g}mps" + ("_paper" if a.paper else "")
    log = a.out / f"{tag}.jsonl"
    if not a.summarise_only:
        seeds = a.seeds if a.seeds is not None else range(a.first_seed, a.first_seed + a.runs)
        jobs = [(s, a.speed, a.model, a.paper) for s in seeds]
        with open(log, "w") as f:
            if a.batch > 0:
                seeds = list(seeds)
                chunks = [
                    (seeds[i : i + a.batch], a.speed, a.model, a.paper)
                    for i in range(0, len(seeds), a.batch)
                ]
                with multiprocessing.Pool(max(1, a.workers)) as pool:
                    for rows in pool.imap(batch_runs, chunks):
                        for row in rows:
                            f.write(json.dumps(row) + "\n")
                        f.flush()
            elif a.workers > 1:
                with multiprocessing.Pool(a.workers) as pool:
                    for row in pool.imap(one_run, jobs, chunksize=4):
                        f.write(json.dumps(row) + "\n")
                        f.flush()
            else:
                for job in jobs:
                    f.write(json.dumps(one_run(job)) + "\n")
                    f.flush()
    rows = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    summary = summarise(rows)
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k[0] == "t", k))
    with open(a.out / f"{tag}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    (a.out / f"{tag}.json").write_text(json.dumps(summary, indent=1))
    figures(rows, summary, a.out, tag, a.speed, a.model, a.paper)
    print(json.dumps(summary, indent=1))  # noqa: T201 (a script)


if __name__ == "__main__":
    main()
