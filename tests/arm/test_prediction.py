"""The arm with the core's one-step prediction, the kinematic loop on q_des, saturation
defaults, the applied rates, check() and the scenario checks of the band and the step count."""

from __future__ import annotations

import copy
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from setbased.arm import (
    ArmController,
    ArmState,
    Backend,
    ColumnTask,
    DHChain,
    JointLimitTask,
    PositionFovTask,
)
from setbased.cli.main import main
from setbased.errors import InvalidParameterError, ScenarioError, UnsafeStartError
from setbased.scenarios import load_scenario, parse_scenario
from setbased.scenarios.arm import ArmScenario
from setbased.sim.arm import ArmResult, check, compute_metrics, simulate
from setbased.sim.arm_build import build_controller

from .conftest import Q0

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTIN = Path(__file__).parents[2] / "src" / "setbased" / "scenarios" / "builtin"


def _data(name: str = "ur5-column") -> dict[str, Any]:
    with (BUILTIN / f"{name}.toml").open("rb") as handle:
        return copy.deepcopy(tomllib.load(handle))


def _single_step_releases(result: ArmResult) -> list[float]:
    """Times at which a set task frozen at the steps before and after was free."""
    f = result.frozen
    gap = f[:-2] & ~f[1:-1] & f[2:]
    return [float(result.time_s[i + 1]) for i in np.flatnonzero(gap.any(axis=1))]


# --- item 1: the prediction reaches the scenarios ---------------------------------------


def test_scenario_period_reaches_the_stack_and_the_kernel() -> None:
    scenario = load_scenario("ur5-column")
    controller = build_controller(scenario, backend="auto")
    assert controller.stack.dt_s == pytest.approx(1.0 / 125.0)


def test_column_is_not_released_while_heading_in_at_3_456_s(column_run: ArmResult) -> None:
    """Before the prediction, the column was released for one step at t = 3.456 s while the
    distance rate was -0.127 m/s (mode 2 -> 1 -> 2)."""
    i = round(3.456 * 125)
    assert column_run.mode[i - 1 : i + 2].tolist() == [2, 2, 2]
    assert all(abs(t - 3.456) > 0.05 for t in _single_step_releases(column_run))
    # Every release leaves the next free step outside the band (the core's rule).
    lo, band, dt = 0.10, column_run.scenario.solver.band_m, column_run.scenario.dt_s
    released = np.flatnonzero(column_run.frozen[:-1, 0] & ~column_run.frozen[1:, 0]) + 1
    for j in released:
        sigma, rate = column_run.set_values[j, 0], column_run.set_rates[j, 0]
        assert sigma + rate * dt > lo + band


def test_column_switches_into_and_out_of_avoidance_once(column_run: ArmResult) -> None:
    assert compute_metrics(column_run)["mode_switches"] == 2


def test_high_gain_column_keeps_the_safe_set() -> None:
    """gain_per_s = 10: 8 cm/s x 8 ms per step; without the prediction the column was entered
    by 1.45 mm (one safe-set violation)."""
    base = load_scenario("ur5-column")
    task = base.task.model_copy(update={"gain_per_s": 10.0})
    scenario = base.model_copy(update={"task": task, "duration_s": 10.0})
    m = compute_metrics(simulate(scenario, backend="auto"))
    assert m["safe_set_violations"] == 0
    assert m["min_clearance_m"] >= 0.0
    assert m["converged"] is True


@pytest.mark.parametrize("name", ["ur5-sphere", "ur5-multi"])
def test_other_builtins_keep_the_band(name: str) -> None:
    m = compute_metrics(simulate(load_scenario(name), backend="auto"))
    assert m["min_clearance_m"] >= load_scenario(name).solver.band_m - 1e-4
    assert m["safe_set_violations"] == 0
    assert m["converged"] is True


# --- item 2: the kinematic loop is closed on q_des ----------------------------------------


def test_lag_does_not_feed_back_into_the_controller() -> None:
    """tau = 0.1 s: q_des keeps the band (the controller sees q_des), the real arm q lags
    behind it; before (loop closed on q) the clearance of q was -15 mm."""
    base = load_scenario("ur5-column")
    robot = base.robot.model_copy(update={"tracking_time_constant_s": 0.1})
    lagged = base.model_copy(update={"robot": robot, "duration_s": 8.0})
    result = simulate(lagged, backend="auto")
    assert np.max(np.abs(result.q - result.q_des)) > 1e-3
    m = compute_metrics(result)
    assert m["min_reference_clearance_m"] >= base.solver.band_m - 1e-4
    assert 0.0 < m["min_clearance_m"] < m["min_reference_clearance_m"]  # measured on q
    np.testing.assert_allclose(
        result.clearance_m[:, 0], result.measured_set_values[:, 0] - 0.10, atol=1e-15
    )


# --- item 3: bad input --------------------------------------------------------------------


def _error(data: dict[str, Any]) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, source="bad.toml")
    return info.value


def test_set_narrower_than_twice_the_band_names_the_field() -> None:
    data = _data()
    data["joint_limits"] = {"joints": [4], "lower_deg": [35.5], "upper_deg": [35.7]}
    err = _error(data)
    assert err.field == "joint_limits"
    assert "controller.band_rad" in err.problem
    # A model built past the schema (model_copy) is caught by the build, field named too.
    limits = parse_scenario(
        {**data, "joint_limits": {"joints": [4], "lower_deg": [0.0], "upper_deg": [90.0]}}
    ).joint_limits
    narrow = limits.model_copy(update={"lower_deg": [35.5], "upper_deg": [35.7]})
    scenario = load_scenario("ur5-column").model_copy(update={"joint_limits": narrow})
    with pytest.raises(ScenarioError) as info:
        check(scenario)
    assert info.value.field == "joint_limits.upper_deg.0"


def test_narrow_set_cli_exit_2_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (BUILTIN / "ur5-column.toml").read_text()
    path = tmp_path / "narrow.toml"
    path.write_text(
        text + "\n[joint_limits]\njoints = [4]\nlower_deg = [35.5]\nupper_deg = [35.7]\n"
    )
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "joint_limits" in err
    assert str(path) in err


@pytest.mark.parametrize(
    ("rate_hz", "reason"),
    [(1e-9, "steps"), (1e9, "exceeds 10000")],  # too few steps; beyond any servo loop's rate
)
def test_step_count_must_be_between_one_and_the_cap(rate_hz: float, reason: str) -> None:
    data = _data()
    data["rate_hz"] = rate_hz
    err = _error(data)
    assert err.field == "rate_hz"
    assert reason in err.problem


def test_duplicate_joint_limits_name_the_field() -> None:
    data = _data()
    data["joint_limits"] = {"joints": [4, 4], "lower_deg": [-90, -80], "upper_deg": [90, 80]}
    assert _error(data).field == "joint_limits.joints"


@pytest.mark.parametrize("name", ["joint-limit-4", "position+fov", "position"])
def test_obstacle_may_not_take_a_builtin_task_name(name: str) -> None:
    data = _data()
    data["obstacles"][0]["name"] = name
    err = _error(data)
    assert err.field == "obstacles.0.column.name"
    assert "built-in" in err.problem


@pytest.mark.parametrize(
    ("path", "field"),
    [
        (("obstacles", 0, "axis"), "obstacles.0.column.axis"),
        (("task", "view_direction"), "task.view_direction"),
    ],
)
def test_zero_vectors_name_their_field(path: tuple[Any, ...], field: str) -> None:
    data = _data()
    target: Any = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = [0.0, 0.0, 0.0]
    err = _error(data)
    assert err.field == field
    assert "non-zero" in err.problem


# --- item 4: check() ----------------------------------------------------------------------


def test_check_rejects_what_simulate_rejects() -> None:
    for name in ("ur5-column", "ur5-sphere", "ur5-multi"):
        check(load_scenario(name))  # no error
    inside = _data()
    inside["obstacles"][0]["point_m"] = [0.5, -0.35, 0.0]
    with pytest.raises(UnsafeStartError, match="ur5-column: column"):
        check(parse_scenario(inside))
    outside = _data()
    outside["joint_limits"] = {"joints": [1], "lower_deg": [0.0], "upper_deg": [90.0]}
    with pytest.raises(UnsafeStartError, match="joint-limit-1"):
        check(parse_scenario(outside))


# --- item 5: joint-speed saturation on by default ------------------------------------------


def _stack(robot: DHChain) -> list[Any]:
    return [
        ColumnTask([0.52, 0.0, 0.15], [0, 0, -1], radius_m=0.1),
        PositionFovTask([0.55, 0.40, 0.30], [1, 0, 0], gain=0.4),
    ]


def test_controller_saturates_by_default(robot: DHChain) -> None:
    default = ArmController(robot, _stack(robot))
    np.testing.assert_array_equal(default.speed_limits_rps, np.full(6, math.pi))
    assert ArmController(robot, _stack(robot), speed_limits_rps=None).speed_limits_rps is None
    one = ArmController(robot, _stack(robot), speed_limits_rps=1.0)
    np.testing.assert_array_equal(one.speed_limits_rps, np.ones(6))
    with pytest.raises(InvalidParameterError, match="speed_limits_rps"):
        ArmController(robot, _stack(robot), speed_limits_rps=[1.0, -1.0, 1, 1, 1, 1])


def test_custom_chain_scenario_saturates_at_pi_unless_turned_off() -> None:
    data = _data()
    data["robot"]["preset"] = "custom"
    data["robot"]["dh"] = {
        "a_m": [0.0, -0.425, -0.392, 0.0, 0.0, 0.0],
        "d_m": [0.089, 0.0, 0.0, 0.109, 0.095, 0.082],
        "alpha_deg": [90.0, 0.0, 0.0, 90.0, -90.0, 0.0],
    }
    limits = build_controller(parse_scenario(data)).speed_limits_rps
    np.testing.assert_array_equal(limits, np.full(6, math.pi))
    data["robot"]["saturate_joint_speed"] = False
    assert build_controller(parse_scenario(data)).speed_limits_rps is None
    assert isinstance(parse_scenario(data), ArmScenario)


# --- item 6: recorded rates are those of the applied velocity ------------------------------


@pytest.mark.parametrize("backend", ["reference", "auto"])
def test_recorded_rates_are_of_the_saturated_velocity(robot: DHChain, backend: Backend) -> None:
    limit = JointLimitTask(0, lower_rad=-3.0, upper_rad=3.0)
    eq = PositionFovTask([0.55, 0.40, 0.30], [1, 0, 0], gain=5.0)
    controller = ArmController(
        robot,
        [limit, eq],
        speed_limits_rps=0.05,
        dt_s=0.008,
        backend=backend,
    )
    out = controller.compute(Q0)
    assert out.scale < 0.5
    assert np.max(np.abs(out.q_dot)) == pytest.approx(0.05)
    np.testing.assert_allclose(out.set_rates, [out.q_dot[0]], atol=1e-12)
    state = ArmState.compute(robot, Q0)
    assert limit.value(state) == pytest.approx(out.set_values[0])
