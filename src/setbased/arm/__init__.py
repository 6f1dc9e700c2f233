"""The redundant manipulator application (Sections 3-4): DH chains, the UR5, arm tasks.

Build your own stack in a few lines::

    from setbased.arm import ArmController, ColumnTask, PositionFovTask, ur5

    robot = ur5()
    controller = ArmController(
        robot,
        [ColumnTask([0.52, 0.0, 0.15], [0, 0, -1], radius_m=0.10),
         PositionFovTask([0.55, 0.40, 0.30], [1, 0, 0], gain=0.4)],
    )
    q_dot = controller.compute(q).q_dot
"""

from setbased.arm.collision import BroadPhase, CollisionPairTask, GeomPair
from setbased.arm.controller import ArmController, ArmStep, Backend
from setbased.arm.dh import DHChain, dh_transform
from setbased.arm.fast import ArmPredictor, FastArmStep, numba_available
from setbased.arm.kinematics import ArmState, LinkPoint, end_effector
from setbased.arm.mjcontrol import MjArmController, MjArmRecord
from setbased.arm.mjmodel import MjArm, MjArmState, ModelLoadError
from setbased.arm.mjtasks import SiteAxisTask, SitePositionTask, self_pairs, whole_body_pairs
from setbased.arm.obstacles import CapsuleTask, ColumnTask, JointLimitTask, ObstacleTask, SphereTask
from setbased.arm.saturation import Saturated, saturate_joint_speed
from setbased.arm.tasks import FovAxisTask, FovTask, PositionFovTask, PositionTask, StackedTask
from setbased.arm.ur5 import (
    UR5_JOINT_LIMITS_RAD,
    UR5_JOINT_SPEED_LIMITS_RPS,
    UR5_PRESETS,
    ur5,
)

__all__ = [
    "UR5_JOINT_LIMITS_RAD",
    "UR5_JOINT_SPEED_LIMITS_RPS",
    "UR5_PRESETS",
    "ArmController",
    "ArmPredictor",
    "ArmState",
    "ArmStep",
    "Backend",
    "BroadPhase",
    "CapsuleTask",
    "CollisionPairTask",
    "ColumnTask",
    "DHChain",
    "FastArmStep",
    "FovAxisTask",
    "FovTask",
    "GeomPair",
    "JointLimitTask",
    "LinkPoint",
    "MjArm",
    "MjArmController",
    "MjArmRecord",
    "MjArmState",
    "ModelLoadError",
    "ObstacleTask",
    "PositionFovTask",
    "PositionTask",
    "Saturated",
    "SiteAxisTask",
    "SitePositionTask",
    "SphereTask",
    "StackedTask",
    "dh_transform",
    "end_effector",
    "numba_available",
    "saturate_joint_speed",
    "self_pairs",
    "ur5",
    "whole_body_pairs",
]
