"""Turn a validated :class:`ArmScenario` into the arm's chain, tasks and controller.

Degrees are converted to radians here (fields ending in ``_deg``), the only place they occur.
Stack order: obstacle tasks (in file order), then joint-limit tasks, all high priority, then
the position + field-of-view equality task, stacked as one level (Section 4.2).
"""

from __future__ import annotations

import math

from setbased.arm.controller import ArmController, Backend
from setbased.arm.dh import DHChain
from setbased.arm.kinematics import ArmState, LinkPoint
from setbased.arm.obstacles import CapsuleTask, ColumnTask, JointLimitTask, SphereTask
from setbased.arm.tasks import FovAxisTask, PositionFovTask, PositionTask, StackedTask
from setbased.arm.ur5 import UR5_JOINT_SPEED_LIMITS_RPS, ur5
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError
from setbased.scenarios.arm import ArmScenario, CapsuleObstacle, ColumnObstacle, SphereObstacle

__all__ = ["build_chain", "build_controller", "build_tasks"]


def build_chain(scenario: ArmScenario) -> DHChain:
    """The scenario's DH chain (a UR5 preset or the custom table)."""
    robot = scenario.robot
    if robot.preset == "ur5":
        return ur5("paper")
    if robot.preset == "ur5-nominal":
        return ur5("nominal")
    dh = robot.dh
    if dh is None:  # excluded by the schema; kept for the type checker
        raise InvalidParameterError("robot.dh", None, "preset 'custom' needs a DH table")
    return DHChain.from_table(
        a_m=dh.a_m,
        d_m=dh.d_m,
        alpha_rad=[math.radians(v) for v in dh.alpha_deg],
        offset_rad=None if dh.offset_deg is None else [math.radians(v) for v in dh.offset_deg],
        name=scenario.name,
    )


def _obstacle(
    spec: SphereObstacle | ColumnObstacle | CapsuleObstacle,
) -> SetBasedTask[ArmState]:
    point = LinkPoint(spec.link, (spec.offset_m[0], spec.offset_m[1], spec.offset_m[2]))
    if isinstance(spec, SphereObstacle):
        return SphereTask(spec.center_m, radius_m=spec.radius_m, point=point, name=spec.name)
    if isinstance(spec, ColumnObstacle):
        return ColumnTask(
            spec.point_m, spec.axis, radius_m=spec.radius_m, point=point, name=spec.name
        )
    return CapsuleTask(
        spec.point_m,
        spec.axis,
        length_m=spec.length_m,
        radius_m=spec.radius_m,
        point=point,
        name=spec.name,
    )


def build_tasks(
    scenario: ArmScenario,
) -> list[EqualityTask[ArmState] | SetBasedTask[ArmState]]:
    """The task stack of the scenario, highest priority first."""
    levels: list[EqualityTask[ArmState] | SetBasedTask[ArmState]] = [
        _obstacle(o) for o in scenario.obstacles
    ]
    limits = scenario.joint_limits
    if limits is not None:
        for joint, lo, hi in zip(limits.joints, limits.lower_deg, limits.upper_deg):
            levels.append(
                JointLimitTask(joint - 1, lower_rad=math.radians(lo), upper_rad=math.radians(hi))
            )
    task = scenario.task
    if task.fov == "norm":
        levels.append(
            PositionFovTask(
                task.goal_m, task.view_direction, gain=task.gain_per_s, epsilon=task.fov_epsilon
            )
        )
    else:
        stacked = [
            PositionTask(task.goal_m, gain=task.gain_per_s),
            FovAxisTask(task.view_direction, gain=task.gain_per_s),
        ]
        levels.append(StackedTask(stacked))
    return levels


def build_controller(scenario: ArmScenario, *, backend: Backend = "reference") -> ArmController:
    """The scenario's :class:`ArmController` (speed limits default to the UR5's)."""
    chain = build_chain(scenario)
    limits = scenario.robot.joint_speed_limit_rps
    if limits is None and scenario.robot.preset != "custom":
        limits = list(UR5_JOINT_SPEED_LIMITS_RPS)
    ctl = scenario.controller
    return ArmController(
        chain,
        build_tasks(scenario),
        damping=ctl.damping,
        band=ctl.band,
        mode_order=ctl.mode_order,
        speed_limits_rps=limits,
        backend=backend,
    )
