"""The Robotarium's safety judgement of a run, recomputed from recorded poses and commands.

As the Robotarium simulator does on every ``step()`` after initialisation, on the poses
before integration (the rules of ``rps`` version 2.1):

1. boundary: each robot centre outside the arena counts one error;
2. collision: each pair whose collider centres (``collision_offset_m`` ahead of the axle
   centre) are at most ``collision_diameter_m`` apart counts one error;
3. actuator: each unclipped command needing a wheel above its limit counts one warning.

A run is accepted when it has no errors; warnings are reported but accepted.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from setbased._validation import FloatArray
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import ROBOTS, RobotParams, wheel_speeds
from setbased.unicycle.kernel import neighbour_pairs

__all__ = ["RobotariumVerdict", "check_run_dir", "judge_run"]


@dataclass(frozen=True)
class RobotariumVerdict:
    """The Robotarium's verdict on a run.

    Attributes:
        robot: Robot preset name.
        agents: N.
        steps: Judged steps.
        collision_pair_steps: Pair-steps flagged by the offset collider.
        boundary_steps: Robot-steps with the centre outside the arena.
        actuator_warnings: Robot-steps whose command needs a wheel above its limit.
        first_collision: (step, i, j) of the first collision, or None.
        first_boundary: (step, robot) of the first boundary error, or None.
        boundary_checked: False for open-plane swarms (no arena).
    """

    robot: str
    agents: int
    steps: int
    collision_pair_steps: int
    boundary_steps: int
    actuator_warnings: int
    first_collision: tuple[int, int, int] | None
    first_boundary: tuple[int, int] | None
    boundary_checked: bool = True

    @property
    def accepted(self) -> bool:
        """True when the run has no collision and no boundary error."""
        return self.collision_pair_steps == 0 and self.boundary_steps == 0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields plus ``accepted``."""
        out = asdict(self)
        out["accepted"] = self.accepted
        return out

    def summary_lines(self) -> list[str]:
        """Human-readable verdict in the terms of the Robotarium's ``debug()``."""
        lines = [
            f"Robotarium check: {self.agents} robots ({self.robot}), {self.steps} steps",
            f"  collisions: {self.collision_pair_steps} pair-steps"
            + (
                f" (first at step {self.first_collision[0]}: robots "
                f"{self.first_collision[1]} and {self.first_collision[2]})"
                if self.first_collision
                else ""
            ),
            f"  boundary: {self.boundary_steps} robot-steps"
            + ("" if self.boundary_checked else " (not checked: open plane)")
            + (
                f" (first at step {self.first_boundary[0]}: robot {self.first_boundary[1]})"
                if self.first_boundary
                else ""
            ),
            f"  actuator-limit warnings: {self.actuator_warnings} robot-steps",
        ]
        if not self.accepted:
            lines.append(
                "Errors detected (collisions or boundary): the script will NOT run "
                "on the Robotarium."
            )
        elif self.actuator_warnings:
            lines.append(
                "No errors, but actuator limits were exceeded (wheels clipped): the "
                "script will still run on the Robotarium."
            )
        else:
            lines.append("No errors or warnings: the script will run on the Robotarium.")
        return lines


def judge_run(
    poses: FloatArray, commands: FloatArray, robot: RobotParams, *, check_boundary: bool = True
) -> RobotariumVerdict:
    """Judge a run.

    Args:
        poses: Poses at each ``step()`` before integration, shape (T, 3, N).
        commands: Unclipped (v, omega) sent at each step, shape (T, 2, N).
        robot: Robot constants (arena, collider, wheels).
        check_boundary: Count arena errors (off for open-plane swarms).
    """
    if poses.ndim != 3 or poses.shape[1] != 3:
        raise InvalidParameterError("poses", poses.shape, "must have shape (T, 3, N)")
    if commands.shape != (poses.shape[0], 2, poses.shape[2]):
        raise InvalidParameterError("commands", commands.shape, "must have shape (T, 2, N)")
    steps, _, n = poses.shape
    collisions = 0
    first_collision: tuple[int, int, int] | None = None
    off = robot.collision_offset_m
    cx = poses[:, 0] + off * np.cos(poses[:, 2])
    cy = poses[:, 1] + off * np.sin(poses[:, 2])
    for k in range(steps):
        i, j, _ = neighbour_pairs(cx[k], cy[k], robot.collision_diameter_m)
        if i.size:
            collisions += int(i.size)
            if first_collision is None:
                first_collision = (k, int(j[0]), int(i[0]))
    boundary = 0
    first_boundary: tuple[int, int] | None = None
    if check_boundary:
        (x0, x1), (y0, y1) = robot.arena_x_m, robot.arena_y_m
        x, y = poses[:, 0], poses[:, 1]
        out = (x < x0) | (x > x1) | (y < y0) | (y > y1)
        boundary = int(np.count_nonzero(out))
        if boundary:
            k, r = np.argwhere(out)[0]
            first_boundary = (int(k), int(r))
    wheels = wheel_speeds(np.moveaxis(commands, 1, 0).reshape(2, -1), robot)
    limit = robot.max_wheel_speed_radps
    over = (np.abs(wheels.left) > limit) | (np.abs(wheels.right) > limit)
    return RobotariumVerdict(
        robot=robot.name,
        agents=n,
        steps=steps,
        collision_pair_steps=collisions,
        boundary_steps=boundary,
        actuator_warnings=int(np.count_nonzero(over)),
        first_collision=first_collision,
        first_boundary=first_boundary,
        boundary_checked=check_boundary,
    )


def check_run_dir(run_dir: Path) -> RobotariumVerdict:
    """Judge the run saved in ``run_dir/series.npz`` by ``setbased run``.

    Raises:
        InvalidParameterError: no readable unicycle ``series.npz`` in ``run_dir`` (missing,
            corrupt, or with missing or mis-shaped arrays).
    """
    path = Path(run_dir) / "series.npz"
    if not path.is_file():
        raise InvalidParameterError(
            "run_dir",
            str(run_dir),
            "has no series.npz (run 'setbased run' on a unicycle scenario with --out DIR first)",
        )
    try:
        with path.open("rb") as fh:
            data = np.load(fh, allow_pickle=False)
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise InvalidParameterError(
                    "run_dir", str(path), "series.npz is a single array, not a saved run"
                )
            with data:
                missing = [k for k in ("poses", "commands", "robot") if k not in data.files]
                if missing:
                    raise InvalidParameterError(
                        "run_dir",
                        str(path),
                        f"series.npz is not a unicycle run (missing {missing})",
                    )
                robot_name = str(data["robot"])
                poses = np.asarray(data["poses"], dtype=np.float64)
                commands = np.asarray(data["commands"], dtype=np.float64)
                check = bool(data["robotarium"]) if "robotarium" in data.files else True
    except InvalidParameterError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise InvalidParameterError(
            "run_dir",
            str(path),
            f"{path} is missing or corrupt, not a saved run ({type(exc).__name__})",
        ) from None
    if robot_name not in ROBOTS:
        raise InvalidParameterError(f"{path}: robot", robot_name, "unknown robot")
    if poses.ndim != 3 or commands.ndim != 3 or poses.shape[0] < commands.shape[0]:
        raise InvalidParameterError(
            f"{path}: poses",
            (poses.shape, commands.shape),
            "poses must have shape (T + 1, 3, N) and commands (T, 2, N)",
        )
    try:
        return judge_run(
            poses[: commands.shape[0]], commands, ROBOTS[robot_name], check_boundary=check
        )
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{path}: {exc.field}", exc.value, exc.problem) from None
