"""Figures of the crowd extension for docs/unicycle.md (written to docs/figures/).

    python docs/scripts/crowd_figures.py

* ``crowd-arena-12.png``: the same random 12-agent GTernal arena crowd (seed 43, measured
  velocities) with the paper's method and with the crowd extension: trajectories and the
  closest pair distance over time against R_s.
* ``crowd-arena-speed.png``: the crowd extension's speed factor of every agent over time.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from setbased.unicycle.crowds import random_arena_crowd
from setbased.unicycle.setup import build
from setbased.plotting.unicycle import plot_trajectories
from setbased.sim.unicycle import robotarium_verdict, simulate_setup

OUT = Path(__file__).parents[1] / "figures"


def main() -> int:
    OUT.mkdir(exist_ok=True)
    runs = {}
    for crowd in (False, True):
        scenario, _ = random_arena_crowd(
            np.random.default_rng(43),
            n_agents=12,
            preset="gternal",
            velocities="measured",
            crowd=crowd,
        )
        runs[crowd] = simulate_setup(build(scenario), stop_when_arrived=True)
    fig, axes = plt.subplots(2, 2, figsize=(13.0, 8.0), gridspec_kw={"height_ratios": [3, 1.3]})
    for col, crowd in enumerate((False, True)):
        r = runs[crowd]
        v = robotarium_verdict(r)
        plot_trajectories(r, ax=axes[0, col])
        label = "crowd extension" if crowd else "paper's Algorithms 4-5"
        axes[0, col].set_title(
            f"{label}: {int(r.arrived[-1].sum())}/12 arrived in {r.t_s[-1]:.0f} s, "
            f"{v.collision_pair_steps} collision / {v.boundary_steps} boundary errors",
            fontsize=9,
        )
        ax = axes[1, col]
        ax.plot(r.t_s, r.min_pair_distance_m, "k", lw=1.0, label="closest pair")
        ax.axhline(r.setup.params.safe_radius_m, color="red", lw=1.2, label="R_s")
        ax.set_ylim(0.0, 0.6)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("distance [m]")
        ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(OUT / "crowd-arena-12.png", dpi=110)
    plt.close(fig)
    r = runs[True]
    fig, ax = plt.subplots(figsize=(9.0, 3.0))
    img = ax.imshow(
        r.speed_factor.T,
        aspect="auto",
        interpolation="nearest",
        extent=(0.0, r.t_s[-1], r.n_agents + 0.5, 0.5),
        cmap="viridis",
        vmin=0.0,
        vmax=1.0,
    )
    fig.colorbar(img, ax=ax, label="speed factor s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("agent")
    ax.set_title("crowd extension: speed factor per agent (0 after arrival)", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "crowd-arena-speed.png", dpi=110)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
