"""``setbased bench swarm``: one whole vectorised controller step for N agents (swarm-crossing).

The closed loop of the ``swarm-crossing`` scenario in its dense variant (four streams, lanes
0.65 m apart, today's constants, planned velocities) is run for ``warmup`` untimed steps so that the
streams are interacting, then each controller step (:meth:`SwarmController.step`: path
projection, LOS, grid neighbour search, Algorithms 4-5 with the priority sweeps) is timed on
its own; the integration between steps is not timed. The peer is ORCA (C++ RVO2 via
pyrvo): about 5 ms per step for 1000 agents as a Python user drives it, 1.4 ms for its C++
core alone (figures from the issue; pyrvo is not a dependency).
"""

from __future__ import annotations

import gc
import time
from typing import Any

import numpy as np

from setbased.bench.timing import TimingStats
from setbased.errors import InvalidParameterError
from setbased.multiagent.kernel import SwarmController
from setbased.multiagent.setup import build
from setbased.platforms.unicycle import integrate, si_to_uni
from setbased.scenarios import load_scenario

__all__ = ["DENSE", "GOAL_1000_US", "PEER_ORCA_1000_US", "run"]

#: The benchmark's dense variant of swarm-crossing: four streams, lanes 0.65 m apart.
DENSE: dict[str, object] = {"streams": 4, "spacing_m": 0.65, "gap_m": 0.3}

#: Goal for N = 1000 [us per step] and the C++ core of the peer we aim for.
GOAL_1000_US = 5000.0
PEER_ORCA_1000_US = 1400.0


def run(
    *, steps: int | None = None, agents: int | None = None, warmup: int = 150
) -> dict[str, Any]:
    """Time ``steps`` controller steps of swarm-crossing with ``agents`` agents.

    Args:
        steps: Timed steps (default 200).
        agents: N (default 1000).
        warmup: Untimed closed-loop steps first (the streams start to interact).

    Returns:
        ``median_us``, ``p99_us``, ``mean_us``, ``min_us``, ``steps``, ``agents``, plus the
        average number of engaged pairs and of avoiding agents per timed step.
    """
    n = 1000 if agents is None else int(agents)
    timed = 200 if steps is None else int(steps)
    if n < 1:
        raise InvalidParameterError("agents", agents, "must be at least 1")
    if timed < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    base = load_scenario("swarm-crossing")
    assert base.generator is not None  # the built-in file has one
    scenario = base.model_copy(
        update={"generator": base.generator.model_copy(update=DENSE | {"agents": n})}
    )
    setup = build(scenario)
    ctrl = SwarmController(setup.path_arrays, setup.params, setup.theta0)
    robot, limit = setup.preset.robot, setup.angular_velocity_limit
    poses = setup.poses0.copy()
    samples = np.empty(timed)
    engaged = 0
    avoiding = 0
    clock = time.perf_counter_ns
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for k in range(warmup + timed):
            t0 = clock()
            out = ctrl.step(poses)
            t1 = clock()
            if k >= warmup:
                samples[k - warmup] = t1 - t0
                engaged += int(out.n_engaged.sum())
                avoiding += int(np.count_nonzero(out.active >= 0))
            poses = integrate(poses, si_to_uni(out.dxi, poses, angular_velocity_limit=limit), robot)
    finally:
        if was_enabled:
            gc.enable()
    us = samples / 1000.0
    stats = TimingStats(
        median_us=float(np.median(us)),
        p99_us=float(np.percentile(us, 99)),
        mean_us=float(np.mean(us)),
        min_us=float(np.min(us)),
        steps=timed,
    )
    out_dict = stats.as_dict()
    out_dict.update(
        agents=n,
        engaged_pairs_per_step=engaged / timed,
        avoiding_agents_per_step=avoiding / timed,
        velocities="planned" if setup.params.planned else "measured",
        goal_1000_us=GOAL_1000_US,
        peer_orca_cpp_1000_us=PEER_ORCA_1000_US,
    )
    return out_dict
