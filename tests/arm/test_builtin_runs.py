"""ur5-sphere and ur5-multi: safe, converged, and (multi) several set tasks active at once."""

from __future__ import annotations

import numpy as np

from setbased.scenarios import load_scenario
from setbased.sim.arm import compute_metrics, simulate


def test_ur5_sphere_avoids_and_converges() -> None:
    result = simulate(load_scenario("ur5-sphere"), backend="auto")
    m = compute_metrics(result)
    assert m["safe_set_violations"] == 0
    assert m["min_clearance_m"] >= -1e-3
    assert m["time_in_avoidance_s"] > 0.0
    assert m["converged"] is True


def test_ur5_multi_exercises_the_mode_search() -> None:
    result = simulate(load_scenario("ur5-multi"), backend="auto")
    m = compute_metrics(result)
    assert len(result.set_names) == 5
    assert m["safe_set_violations"] == 0
    assert m["set_task_violations"] == 0
    assert m["converged"] is True
    assert result.frozen.sum(axis=1).max() >= 2  # two set tasks frozen at the same time
    assert np.all(result.frozen.any(axis=0)[:4])  # every obstacle and wrist 1's limit froze
    assert len(set(result.mode.tolist())) >= 4
    # The wrist guard watches frame 3, not the end effector.
    assert not np.allclose(result.obstacle_points_m[:, 2], result.ee_position_m)
