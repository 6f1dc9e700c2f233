"""Turn a validated :class:`ArmScenario` into the arm's chain, tasks and controller.

Degrees are converted to radians here (fields ending in ``_deg``), the only place they occur.
Stack order: obstacle tasks (in file order, band ``controller.band_m``), then joint-limit tasks
(band ``controller.band_rad``), all high priority, then the position + field-of-view equality
task, stacked as one level (Section 4.2). The stack's one-step prediction uses the scenario's
control period ``1 / rate_hz``.
"""

from __future__ import annotations

import math

from setbased.arm.controller import DEFAULT_SPEED_LIMIT_RPS, ArmController, Backend
from setbased.arm.dh import DHChain
from setbased.arm.kinematics import ArmState, LinkPoint
from setbased.arm.obstacles import CapsuleTask, ColumnTask, JointLimitTask, SphereTask
from setbased.arm.tasks import FovAxisTask, PositionFovTask, PositionTask, StackedTask
from setbased.arm.ur5 import UR5_JOINT_SPEED_LIMITS_RPS, ur5
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError, ScenarioError
from setbased.scenarios.arm import ArmScenario, CapsuleObstacle, ColumnObstacle, SphereObstacle

__all__ = ["build_chain", "build_controller", "build_tasks", "speed_limits"]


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
    spec: SphereObstacle | ColumnObstacle | CapsuleObstacle, band_m: float
) -> SetBasedTask[ArmState]:
    point = LinkPoint(spec.link, (spec.offset_m[0], spec.offset_m[1], spec.offset_m[2]))
    if isinstance(spec, SphereObstacle):
        return SphereTask(
            spec.center_m, radius_m=spec.radius_m, point=point, name=spec.name, band_m=band_m
        )
    if isinstance(spec, ColumnObstacle):
        return ColumnTask(
            spec.point_m,
            spec.axis,
            radius_m=spec.radius_m,
            point=point,
            name=spec.name,
            band_m=band_m,
        )
    return CapsuleTask(
        spec.point_m,
        spec.axis,
        length_m=spec.length_m,
        radius_m=spec.radius_m,
        point=point,
        name=spec.name,
        band_m=band_m,
    )


def build_tasks(
    scenario: ArmScenario,
) -> list[EqualityTask[ArmState] | SetBasedTask[ArmState]]:
    """The task stack of the scenario, highest priority first."""
    solver = scenario.solver
    levels: list[EqualityTask[ArmState] | SetBasedTask[ArmState]] = [
        _obstacle(o, solver.band_m) for o in scenario.obstacles
    ]
    limits = scenario.joint_limits
    if limits is not None:
        band = solver.band_rad
        for i, (joint, lo, hi) in enumerate(zip(limits.joints, limits.lower_deg, limits.upper_deg)):
            if math.radians(hi - lo) <= 2.0 * band:  # the core's rule, named by scenario field
                raise ScenarioError(
                    scenario.name,
                    f"joint_limits.upper_deg.{i}",
                    f"joint {joint}'s set [{lo}, {hi}] deg must be wider than twice "
                    f"controller.band_rad = {band} rad ({math.degrees(2.0 * band):.3g} deg)",
                )
            levels.append(
                JointLimitTask(
                    joint - 1,
                    lower_rad=math.radians(lo),
                    upper_rad=math.radians(hi),
                    band_rad=band,
                )
            )
    task = scenario.task
    if task.fov == "norm":
        levels.append(
            PositionFovTask(
                task.goal_m,
                task.view_direction,
                gain=task.gain_per_s,
                denominator_offset=task.fov_denominator_offset,
            )
        )
    else:
        stacked = [
            PositionTask(task.goal_m, gain=task.gain_per_s),
            FovAxisTask(task.view_direction, gain=task.gain_per_s),
        ]
        levels.append(StackedTask(stacked))
    return levels


def speed_limits(scenario: ArmScenario, n: int) -> list[float] | None:
    """Joint speed limits [rad/s] of the scenario: the given ones, else the UR5's for the
    presets and pi rad/s per joint for a custom chain; None when saturation is turned off."""
    robot = scenario.robot
    if not robot.saturate_joint_speed:
        return None
    if robot.joint_speed_limit_rps is not None:
        return list(robot.joint_speed_limit_rps)
    if robot.preset != "custom":
        return list(UR5_JOINT_SPEED_LIMITS_RPS)
    return [DEFAULT_SPEED_LIMIT_RPS] * n


def build_controller(scenario: ArmScenario, *, backend: Backend | None = None) -> ArmController:
    """The scenario's set-based :class:`ArmController` (``backend`` None: the scenario's
    ``controller.backend``, ``"auto"`` by default).

    Raises:
        ScenarioError: a set-based task's set is not wider than twice its band (or another
            option the controller refuses), naming the scenario field.
    """
    chain = build_chain(scenario)
    ctl = scenario.solver
    levels = build_tasks(scenario)
    try:
        return ArmController(
            chain,
            levels,
            damping=ctl.damping,
            band=ctl.band_m,
            dt_s=scenario.dt_s,
            mode_order=ctl.mode_order,
            hold=ctl.hold,
            speed_limits_rps=speed_limits(scenario, chain.n),
            backend=ctl.backend if backend is None else backend,
        )
    except InvalidParameterError as exc:
        raise ScenarioError(scenario.name, "controller", str(exc)) from None
