"""Benchmark of the guarantee over the random arm family, on both backends.

Run: PYTHONPATH=src python docs/scripts/arm_family.py [--runs 200] [--out docs]

Draws ``--runs`` scenarios with :func:`setbased.arm.random_family.random_arm_scenario` (seeds
0..runs-1), runs each on the fast (numba) and the reference (TaskStack) backend, and writes
``docs/data/arm_family.csv`` (one row per run: every generated parameter and both backends'
metrics), ``docs/figures/arm_family_clearance.png``, ``docs/figures/arm_family_backends.png``
and prints the summary numbers quoted in docs/arm.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from setbased.arm.random_family import random_arm_scenario
from setbased.sim.arm import compute_metrics, simulate


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args()
    rows = []
    for seed in range(args.runs):
        scenario, params = random_arm_scenario(np.random.default_rng(seed))
        row: dict[str, object] = {"seed": seed, **params}
        runs = {}
        for backend in ("fast", "reference"):
            start = time.perf_counter()
            run = simulate(scenario, backend=backend)
            seconds = time.perf_counter() - start
            m = compute_metrics(run)
            runs[backend] = run
            below = np.maximum(run.set_lower - run.set_values, run.set_values - run.set_upper)
            row.update(
                {
                    f"{backend}_min_clearance_m": m["min_clearance_m"],
                    f"{backend}_safe_set_violations": m["safe_set_violations"],
                    f"{backend}_set_task_violations": m["set_task_violations"],
                    f"{backend}_worst_excess": float(np.max(below)),
                    f"{backend}_mode_switches": m["mode_switches"],
                    f"{backend}_converged": m["converged"],
                    f"{backend}_frozen_steps": int(np.count_nonzero(run.mode != 1)),
                    f"{backend}_min_saturation": float(np.min(run.saturation)),
                    f"{backend}_seconds": seconds,
                }
            )
        fast, ref = runs["fast"], runs["reference"]
        row["max_dq_rad"] = float(np.max(np.abs(fast.q - ref.q)))
        row["same_modes"] = bool(np.array_equal(fast.mode, ref.mode))
        rows.append(row)
        print(seed, row["fast_worst_excess"], row["reference_worst_excess"], row["max_dq_rad"])
    table = pd.DataFrame(rows)
    (args.out / "data").mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "data" / "arm_family.csv", index=False)
    figures = args.out / "figures"
    figures.mkdir(parents=True, exist_ok=True)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for backend, marker in (("fast", "o"), ("reference", "x")):
        axes[0].scatter(
            table["band_m"] * 1e3,
            table[f"{backend}_min_clearance_m"] * 1e3,
            marker=marker,
            label=backend,
            alpha=0.6,
        )
        axes[1].hist(
            table[f"{backend}_worst_excess"], bins=40, alpha=0.5, label=backend, log=True
        )
    axes[0].plot([0, 10], [0, 10], "k--", lw=0.8, label="clearance = band")
    axes[0].axhline(0.0, color="r", lw=0.8)
    axes[0].set_xlabel("band_m [mm]")
    axes[0].set_ylabel("min clearance over the run [mm]")
    axes[0].set_title(f"{len(table)} random UR5 scenarios")
    axes[0].legend()
    axes[1].axvline(0.0, color="r", lw=0.8, label="set boundary")
    axes[1].set_xlabel("worst max(lower - sigma, sigma - upper) over every set task [task unit]")
    axes[1].set_ylabel("runs")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(figures / "arm_family_clearance.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    dq = np.maximum(table["max_dq_rad"].to_numpy(), 1e-16)
    ax.hist(np.log10(dq), bins=40)
    ax.set_xlabel("log10 max |q_fast - q_reference| over the closed-loop run [rad]")
    ax.set_ylabel("runs")
    ax.set_title("fast vs reference, closed loop")
    fig.tight_layout()
    fig.savefig(figures / "arm_family_backends.png", dpi=120)
    plt.close(fig)

    for backend in ("fast", "reference"):
        print(
            f"{backend}: runs={len(table)} "
            f"safe_set_violations={int(table[f'{backend}_safe_set_violations'].sum())} "
            f"set_task_violations={int(table[f'{backend}_set_task_violations'].sum())} "
            f"worst_excess={table[f'{backend}_worst_excess'].max():.3e} "
            f"runs_with_frozen={int((table[f'{backend}_frozen_steps'] > 0).sum())} "
            f"runs_saturated={int((table[f'{backend}_min_saturation'] < 1).sum())} "
            f"converged={int(table[f'{backend}_converged'].sum())} "
            f"median_seconds={table[f'{backend}_seconds'].median():.3f}"
        )
    print(
        f"same mode sequence: {int(table['same_modes'].sum())}/{len(table)}; "
        f"max |dq| median {table['max_dq_rad'].median():.2e}, "
        f"max {table['max_dq_rad'].max():.2e} rad"
    )


if __name__ == "__main__":
    main()
