"""Platform-independent set-based kinematic control (Section 2 of the paper and [18])."""

from setbased.core.priority import PriorityLevel, damped_pinv, nullspace_projector, solve_priority
from setbased.core.stack import (
    EvaluatedStack,
    HoldRule,
    ModeOrder,
    SetTaskStatus,
    StackStep,
    TaskStack,
    mode_id,
    select_mode,
    solve_mode,
)
from setbased.core.tangent_cone import (
    in_tangent_cone,
    in_tangent_cone_array,
    in_tangent_cone_band,
    in_tangent_cone_discrete,
    in_tangent_cone_on_bound,
    near_bound,
)
from setbased.core.tasks import EqualityTask, SetBasedTask

__all__ = [
    "EqualityTask",
    "EvaluatedStack",
    "HoldRule",
    "ModeOrder",
    "PriorityLevel",
    "SetBasedTask",
    "SetTaskStatus",
    "StackStep",
    "TaskStack",
    "damped_pinv",
    "in_tangent_cone",
    "in_tangent_cone_array",
    "in_tangent_cone_band",
    "in_tangent_cone_discrete",
    "in_tangent_cone_on_bound",
    "mode_id",
    "near_bound",
    "nullspace_projector",
    "select_mode",
    "solve_mode",
    "solve_priority",
]
