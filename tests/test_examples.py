"""Every example runs headless in seconds (STYLE habit 15) and does what its docstring says.

Each example prints its figures; the tests read them back (or the returned record) and check
the claim: the robot stays outside every set-based task's safe set, the equality task
converges, and the avoidance actually engaged (a mode other than "all free" was visited).
"""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import pytest

EXAMPLES = {p.stem: p for p in sorted((Path(__file__).parent.parent / "examples").glob("*.py"))}


def _run(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> str:
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(EXAMPLES[name]), run_name="__main__")
    out: str = capsys.readouterr().out
    assert not list(tmp_path.iterdir()), "an example writes no files"
    return out


def _number(pattern: str, text: str) -> float:
    match = re.search(pattern, text)
    assert match, (pattern, text)
    return float(match.group(1))


def test_every_example_is_checked() -> None:
    # checked elsewhere: arm_controller_loop in tests/arm/test_api.py, vessel_controller_loop in
    # tests/vessel/test_controller.py, fleet_controller_loop in tests/unicycle/test_fleet.py
    assert set(EXAMPLES) == {
        "arm_controller_loop",
        "arm_custom_stack",
        "arm_own_robot",
        "core_point_robot",
        "fleet_controller_loop",
        "vessel_controller_loop",
        "vessel_guidance_loop",
    }


def test_own_robot_example_keeps_every_pair_clear_and_reaches(
    tmp_path, monkeypatch, capsys
) -> None:
    """A model-file 7-DOF arm, whole-body and self pairs, reaches its goal without contact."""
    out = _run("arm_own_robot", tmp_path, monkeypatch, capsys)
    result = runpy.run_path(str(EXAMPLES["arm_own_robot"]))["main"]()
    assert result["pairs"] > 10
    assert result["closest_m"] >= 0.03 - 1e-3  # the pairs' safe distance, within the band
    assert result["goal_error_m"] < 0.02  # the docstring: to within 2 cm of the goal
    assert f"closest {result['closest_m']:.3f} m" in out


def test_core_example_avoids_and_converges(tmp_path, monkeypatch, capsys) -> None:
    """A point robot passes a spherical obstacle on its way to a goal."""
    out = _run("core_point_robot", tmp_path, monkeypatch, capsys)
    result = runpy.run_path(str(EXAMPLES["core_point_robot"]))["main"]()
    assert result["goal_error_m"] < 1e-3
    assert result["closest_m"] >= result["radius_m"]  # never inside the obstacle
    assert result["closest_m"] < result["radius_m"] + 0.01  # ...and it did pass close by
    assert result["mode_switches"] == 2  # avoidance on at the obstacle, off when clear
    for key, value in result.items():  # what it prints is what it computed
        assert _number(rf"{key}: (\S+)", out) == pytest.approx(value, rel=1e-3)


def test_arm_example_keeps_clear_of_both_obstacles_and_converges(
    tmp_path, monkeypatch, capsys
) -> None:
    """UR5 with a capsule, a wrist sphere and a joint limit above the position+FOV task."""
    out = _run("arm_custom_stack", tmp_path, monkeypatch, capsys)
    assert _number(r"min clearance=(\S+) m", out) > 0.0
    assert _number(r"position error=(\S+) m", out) < 1e-3
    assert "converged=True" in out
    modes = [int(m) for m in re.search(r"modes=\[([\d, ]+)\]", out).group(1).split(",")]
    assert 1 in modes
    assert len(modes) >= 2  # some set-based task was frozen on the way


def test_vessel_example_meets_both_targets_safely(tmp_path, monkeypatch, capsys) -> None:
    """A kinematic ship meets a head-on and a crossing target and returns to its path."""
    out = _run("vessel_guidance_loop", tmp_path, monkeypatch, capsys)
    result = runpy.run_path(str(EXAMPLES["vessel_guidance_loop"]))["main"]()
    capsys.readouterr()
    assert result["closest_m"] >= 0.0  # never inside R_s of either target
    assert result["switches"] >= 4  # into and out of avoidance once per target
    assert abs(result["y_e_m"]) < 1.0  # back on the path at the end
    assert "head-on" in out
    assert "crossing" in out
    assert _number(r"closest approach (\S+) m", out) == pytest.approx(result["closest_m"], abs=0.05)
