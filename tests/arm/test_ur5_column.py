"""The paper's experiment (Section 4.2): ur5-column reproduces Fig. 5-6's behaviour."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from setbased.scenarios import load_scenario
from setbased.sim import run_to_directory
from setbased.sim.arm import ArmResult, compute_metrics, save_series, simulate


def test_metrics_match_figs_5_and_6(column_run: ArmResult) -> None:
    m = compute_metrics(column_run)
    assert m["platform"] == "arm"
    assert m["scenario"] == "ur5-column"
    assert m["steps"] == 3750
    assert m["duration_s"] == 30.0
    assert m["min_clearance_m"] >= -0.001
    assert m["safe_set_violations"] == 0
    assert m["converged"] is True
    assert m["final_position_error_m"] < 1e-3
    assert m["final_fov_error"] < 1e-2
    assert m["time_in_avoidance_s"] > 0.5
    mode = column_run.mode
    assert set(mode.tolist()) == {1, 2}
    into = np.flatnonzero((mode[1:] == 2) & (mode[:-1] == 1))
    out_of = np.flatnonzero((mode[1:] == 1) & (mode[:-1] == 2))
    assert into.size == 1  # one entry into mode 2 ...
    assert out_of.size == 1  # ... and one exit, as in Fig. 6
    assert m["min_clearance_m"] >= 0.005 - 1e-9  # held on the band edge, never inside it
    assert mode[0] == 1
    assert mode[-1] == 1


def test_distance_held_at_radius_while_frozen(column_run: ArmResult) -> None:
    frozen = column_run.frozen[:, 0]
    dist = column_run.set_values[frozen, 0]
    band = column_run.scenario.solver.band_m
    # The prediction freezes the task up to one step's travel (|sigma_dot| dt, under 3 mm
    # here) before it reaches the band.
    step_m = np.max(np.abs(column_run.set_rates[:, 0])) * column_run.scenario.dt_s
    assert step_m < 3e-3
    assert np.all(dist >= 0.10 - 1e-3)
    assert np.all(dist <= 0.10 + band + step_m + 1e-4)  # circling on the boundary
    # HoldRule.TRACK: a frozen task closes on its band edge R + band (never faster than the
    # hold gain 10/s times the gap), so its rate is <= 0 above the edge and it never passes it.
    rates = column_run.set_rates[frozen, 0]
    assert np.all(rates <= 1e-9)
    assert np.all(dist >= 0.10 + band - 1e-9)


def test_paper_hold_rule_gives_zero_rate_while_frozen() -> None:
    """hold = "paper" keeps eq. (4): a frozen task enters with a zero rate."""
    base = load_scenario("ur5-column")
    solver = base.solver.model_copy(update={"hold": "paper", "backend": "reference"})
    run = simulate(base.model_copy(update={"duration_s": 6.0, "controller": solver}))
    frozen = run.frozen[:, 0]
    assert frozen.sum() > 100
    assert np.all(np.abs(run.set_rates[frozen, 0]) < 1e-9)


def test_end_effector_reaches_goal_pointing_along_x(column_run: ArmResult) -> None:
    np.testing.assert_allclose(column_run.ee_position_m[-1], [0.55, 0.40, 0.30], atol=1e-3)
    np.testing.assert_allclose(column_run.ee_axis[-1], [1.0, 0.0, 0.0], atol=1e-2)


def test_fast_default_reproduces_the_paper_run() -> None:
    """The default (numba) path: same mode sequence, no violation, converged."""
    fast = simulate(load_scenario("ur5-column"))
    assert fast.backend == "fast"
    m = compute_metrics(fast)
    assert m["mode_switches"] == 2
    assert m["safe_set_violations"] == 0
    assert m["converged"] is True
    assert m["min_clearance_m"] >= 0.005 - 1e-9


def test_deterministic_identical_arrays(column_run: ArmResult) -> None:
    again = simulate(load_scenario("ur5-column"), backend="reference")
    for key in ("q", "q_dot", "set_values", "equality_error", "mode", "frozen"):
        np.testing.assert_array_equal(getattr(again, key), getattr(column_run, key))


def test_series_keys(column_run: ArmResult, tmp_path: Path) -> None:
    (path,) = save_series(column_run, tmp_path)
    with np.load(path) as data:
        keys = set(data.files)
        assert data["q"].shape == (3751, 6)
        assert data["mode"].shape == (3751,)
    assert {"time_s", "q", "q_dot", "set_values", "mode", "equality_error", "clearance_m"} <= keys


def test_run_to_directory_writes_everything(tmp_path: Path) -> None:
    scenario = load_scenario("ur5-column").model_copy(update={"duration_s": 3.0})
    out = run_to_directory(scenario, tmp_path, animate=True)
    names = {p.name for p in out.files}
    assert {"metrics.json", "series.npz", "fig5_trajectory.png", "fig6_tasks.png"} <= names
    assert "animation.gif" in names
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    for key in (
        "scenario",
        "platform",
        "steps",
        "duration_s",
        "min_clearance_m",
        "safe_set_violations",
        "mode_switches",
        "time_in_avoidance_s",
        "final_position_error_m",
        "final_fov_error",
        "converged",
    ):
        assert key in metrics
    assert (tmp_path / "animation.gif").stat().st_size < 2_000_000
