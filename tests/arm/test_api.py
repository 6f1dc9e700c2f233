"""The curated public API of setbased.arm, name by name, plus the example and the bench."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

import setbased.arm
from setbased.bench import run_bench

EXPECTED = {
    "UR5_JOINT_LIMITS_RAD",
    "UR5_JOINT_SPEED_LIMITS_RPS",
    "UR5_PRESETS",
    "ArmController",
    "ArmPredictor",
    "ArmState",
    "ArmStep",
    "Backend",
    "CapsuleTask",
    "ColumnTask",
    "DHChain",
    "FastArmStep",
    "FovAxisTask",
    "FovTask",
    "JointLimitTask",
    "LinkPoint",
    "ObstacleTask",
    "PositionFovTask",
    "PositionTask",
    "Saturated",
    "SphereTask",
    "StackedTask",
    "dh_transform",
    "end_effector",
    "numba_available",
    "saturate_joint_speed",
    "ur5",
    # arms from model files (MJCF / URDF), whole-body collision pairs
    "BroadPhase",
    "CollisionPairTask",
    "GeomPair",
    "MjArm",
    "MjArmController",
    "MjArmRecord",
    "MjArmState",
    "ModelLoadError",
    "SiteAxisTask",
    "SitePositionTask",
    "self_pairs",
    "whole_body_pairs",
}


def test_all_is_curated() -> None:
    assert set(setbased.arm.__all__) == EXPECTED
    for name in EXPECTED:
        assert getattr(setbased.arm, name) is not None


def test_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    example = Path(__file__).parents[2] / "examples" / "arm_custom_stack.py"
    runpy.run_path(str(example), run_name="__main__")
    assert "converged" in capsys.readouterr().out


def test_bench_reports_figures() -> None:
    out = run_bench("ur5-column", steps=300)
    for key in (
        "median_us",
        "p99_us",
        "steps",
        "backend",
        "reference_median_us",
        "controller_median_us",
        "controller_p99_us",
    ):
        assert key in out
    assert out["median_us"] > 0.0
    assert out["controller_median_us"] > 0.0


def test_controller_loop_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """The controller in a user's own loop (no simulator), with a goal moved every step."""
    example = Path(__file__).parents[2] / "examples" / "arm_controller_loop.py"
    runpy.run_path(str(example), run_name="__main__")
    out = capsys.readouterr().out
    assert "backend=fast" in out
    frozen = int(out.split("frozen steps=")[1].split()[0])
    assert frozen > 50  # the column was engaged
    clearance_mm = float(out.split("min clearance=")[1].split()[0])
    assert clearance_mm >= 5.0 - 1e-6  # never inside the band's edge, never in the column
    tracking_mm = float(out.split("tracking error=")[1].split()[0])
    assert tracking_mm < 1.0  # following the moving goal (feed-forward)
