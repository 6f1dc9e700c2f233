"""Arm scenario files: built-ins load, bad input raises the project's exceptions."""

from __future__ import annotations

import copy
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from setbased.errors import ScenarioError, UnsafeStartError
from setbased.scenarios import load_scenario, parse_scenario
from setbased.scenarios.arm import ArmScenario
from setbased.sim.arm import compute_metrics, simulate

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTIN = Path(__file__).parents[2] / "src" / "setbased" / "scenarios" / "builtin"


def base() -> dict[str, Any]:
    with (BUILTIN / "ur5-column.toml").open("rb") as handle:
        return tomllib.load(handle)


@pytest.mark.parametrize("name", ["ur5-column", "ur5-sphere", "ur5-multi"])
def test_builtins_load(name: str) -> None:
    scenario = load_scenario(name)
    assert isinstance(scenario, ArmScenario)
    assert scenario.platform == "arm"
    assert scenario.name == name
    assert scenario.steps == round(scenario.duration_s * 125)


def test_ur5_column_is_section_4_2() -> None:
    sc = load_scenario("ur5-column")
    assert sc.task.goal_m == [0.55, 0.40, 0.30]
    assert sc.task.view_direction == [1.0, 0.0, 0.0]
    assert sc.task.gain_per_s == 0.4
    (col,) = sc.obstacles
    assert col.kind == "column"
    assert col.point_m == [0.52, 0.0, 0.15]
    assert col.axis == [0.0, 0.0, -1.0]
    assert col.radius_m == 0.10


def _edit(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    data = copy.deepcopy(base())
    target: Any = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return data


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (("obstacles", 0, "axis"), [0.0, 0.0, 0.0], "obstacles.0.column"),
        (("obstacles", 0, "radius_m"), 0.0, "radius_m"),
        (("obstacles", 0, "radius_m"), -0.1, "radius_m"),
        (("obstacles", 0, "radius_m"), float("nan"), "radius_m"),
        (("task", "goal_m"), [0.5, float("inf"), 0.3], "goal_m"),
        (("task", "goal_m"), [0.5, 0.3], "goal_m"),
        (("task", "gaol_m"), [0.5, 0.3, 0.1], "gaol_m"),
        (("robot", "start_q_rad"), [0.0] * 5, "robot"),
        (("robot", "preset"), "ur10", "preset"),
        (("duration_s"), "long", "duration_s"),
        (("obstacles", 0, "kind"), "cube", "obstacles.0"),
    ],
)
def test_bad_fields_raise_scenario_error(path: Any, value: Any, field: str) -> None:
    path = path if isinstance(path, tuple) else (path,)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_edit(path, value), source="test.toml")
    assert field in str(info.value)
    assert "test.toml" in str(info.value)


def test_custom_dh_length_mismatch_raises() -> None:
    data = _edit(("robot", "preset"), "custom")
    data["robot"]["dh"] = {"a_m": [0, 1, 2], "d_m": [0, 0], "alpha_deg": [0, 0, 0]}
    with pytest.raises(ScenarioError, match="d_m has 2 entries"):
        parse_scenario(data, source="dh.toml")


def test_custom_dh_runs() -> None:
    data = _edit(("robot", "preset"), "custom")
    data["robot"]["dh"] = {
        "a_m": [0.0, -0.425, -0.392, 0.0, 0.0, 0.0],
        "d_m": [0.089, 0.0, 0.0, 0.109, 0.095, 0.082],
        "alpha_deg": [90.0, 0.0, 0.0, 90.0, -90.0, 0.0],
    }
    data["duration_s"] = 0.2
    custom = simulate(parse_scenario(data))
    data["robot"] = {"preset": "ur5", "start_q_rad": data["robot"]["start_q_rad"]}
    preset = simulate(parse_scenario(data))
    np.testing.assert_allclose(custom.q, preset.q, atol=1e-12)


def test_toml_syntax_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('platform = "arm"\nname = \n')
    with pytest.raises(ScenarioError, match="TOML syntax error"):
        load_scenario(bad)


def test_start_inside_obstacle_raises_unsafe_start() -> None:
    data = _edit(("obstacles", 0, "point_m"), [0.5, -0.35, 0.0])  # 5 cm from the start
    with pytest.raises(UnsafeStartError, match="column"):
        simulate(parse_scenario(data))


def test_goal_outside_workspace_reports_not_converged() -> None:
    data = _edit(("task", "goal_m"), [3.0, 0.0, 0.3])
    data["duration_s"] = 2.0
    data["obstacles"] = []
    result = simulate(parse_scenario(data))
    metrics = compute_metrics(result)
    assert metrics["converged"] is False
    assert np.all(np.isfinite(result.q))
    assert metrics["steps"] == 250


def test_axis_fov_variant_runs_and_converges() -> None:
    data = _edit(("task", "fov"), "axis")
    data["obstacles"] = []
    data["duration_s"] = 25.0
    result = simulate(parse_scenario(data), backend="auto")
    assert result.backend == "reference"  # the kernel implements only the stacked task
    assert result.equality_error.shape[1] == 6  # position (3) then the axis error (3)
    assert compute_metrics(result)["converged"] is True


def test_start_outside_joint_limit_raises_unsafe_start() -> None:
    data = base()
    data["joint_limits"] = {"joints": [1], "lower_deg": [0.0], "upper_deg": [90.0]}
    with pytest.raises(UnsafeStartError, match="joint-limit-1"):
        simulate(parse_scenario(data))  # q1 starts at -0.57 rad
