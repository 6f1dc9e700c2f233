"""The Robotarium-faithful judgement on crafted runs, and robotarium-check on a run directory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from setbased.cli.main import main
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import GTERNAL
from setbased.unicycle.judge import check_run_dir, judge_run


def _run(frames: list[list[tuple[float, float, float]]], commands: float = 0.05):
    poses = np.array([np.array(f, dtype=float).T for f in frames])  # (T, 3, N)
    cmd = np.zeros((poses.shape[0], 2, poses.shape[2]))
    cmd[:, 0] = commands
    return poses, cmd


def test_robots_facing_at_0_18_m_collide():
    # collider centres 0.025 m ahead of each axle: facing robots 0.18 m apart -> 0.13 <= 0.135
    poses, cmd = _run([[(0.0, 0.0, 0.0), (0.18, 0.0, math.pi)]])
    v = judge_run(poses, cmd, GTERNAL)
    assert v.collision_pair_steps == 1
    assert v.first_collision == (0, 0, 1)
    assert not v.accepted
    assert any("will NOT run" in line for line in v.summary_lines())


def test_robots_back_to_back_at_0_14_m_are_a_near_miss():
    # back to back the collider centres are 0.14 + 0.05 = 0.19 m apart: not flagged
    poses, cmd = _run([[(0.0, 0.0, math.pi), (0.14, 0.0, 0.0)]])
    v = judge_run(poses, cmd, GTERNAL)
    assert v.collision_pair_steps == 0
    assert v.accepted


def test_side_by_side_threshold_is_the_collider_diameter():
    near, _ = _run([[(0.0, 0.0, math.pi / 2), (0.134, 0.0, math.pi / 2)]])
    far, cmd = _run([[(0.0, 0.0, math.pi / 2), (0.137, 0.0, math.pi / 2)]])
    assert judge_run(near, cmd, GTERNAL).collision_pair_steps == 1
    assert judge_run(far, cmd, GTERNAL).collision_pair_steps == 0


def test_boundary_and_actuator_counts():
    poses, cmd = _run([[(1.7, 0.0, 0.0), (0.0, 0.0, 0.0)], [(1.5, 0.0, 0.0), (0.0, 0.0, 0.0)]])
    cmd[1, 1, 1] = 3.0  # needs (0.05 + 0.165) / 0.016 = 13.4 rad/s on one wheel
    v = judge_run(poses, cmd, GTERNAL)
    assert v.boundary_steps == 1
    assert v.first_boundary == (0, 0)
    assert v.actuator_warnings == 1
    assert not v.accepted
    assert judge_run(poses, cmd, GTERNAL, check_boundary=False).accepted


def test_actuator_warnings_alone_are_accepted():
    poses, cmd = _run([[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)]])
    cmd[0, 1] = 3.0
    v = judge_run(poses, cmd, GTERNAL)
    assert v.accepted
    assert "still run" in v.summary_lines()[-1]


def test_check_run_dir_and_cli(tmp_path, capsys):
    poses, cmd = _run([[(0.0, 0.0, 0.0), (0.18, 0.0, math.pi)]] * 3)
    np.savez(tmp_path / "series.npz", poses=poses, commands=cmd, robot=np.array("gternal"))
    assert check_run_dir(tmp_path).collision_pair_steps == 3
    assert main(["robotarium-check", str(tmp_path)]) == 1
    assert "collisions: 3 pair-steps" in capsys.readouterr().out


def test_check_run_dir_without_series(tmp_path, capsys):
    with pytest.raises(InvalidParameterError, match=r"series\.npz"):
        check_run_dir(tmp_path)
    assert main(["robotarium-check", str(tmp_path)]) == 2
    assert "run_dir" in capsys.readouterr().err


@pytest.mark.parametrize(
    "content",
    [b"not an npz file", b"PK\x03\x04 truncated zip"],
)
def test_corrupt_series_is_an_input_error(tmp_path, capsys, content):
    (tmp_path / "series.npz").write_bytes(content)
    with pytest.raises(InvalidParameterError, match=r"series\.npz is missing or corrupt"):
        check_run_dir(tmp_path)
    assert main(["robotarium-check", str(tmp_path)]) == 2  # not 1 ("rejected")
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert str(tmp_path / "series.npz") in err
    assert "Traceback" not in err


def test_series_with_misshaped_arrays_is_an_input_error(tmp_path, capsys):
    np.savez(tmp_path / "series.npz", poses=np.zeros((3, 3)), commands=np.zeros(3), robot="gternal")
    assert main(["robotarium-check", str(tmp_path)]) == 2
    assert "poses" in capsys.readouterr().err


def test_missing_run_directory(tmp_path, capsys):
    assert main(["robotarium-check", str(tmp_path / "nowhere")]) == 2
    assert "has no series.npz" in capsys.readouterr().err
