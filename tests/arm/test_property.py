"""Property: a high-priority set-based task that starts valid stays valid (up to tolerance).

The documented tolerance: the discrete tangent cone freezes a task within the band epsilon of
its bound, so the task can only cross the bound by the second-order drift of one sample of a
frozen motion, far below 1 mm at 125 Hz with the UR5's speed limits.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from setbased.arm import (
    UR5_JOINT_SPEED_LIMITS_RPS,
    ArmController,
    ArmState,
    ColumnTask,
    LinkPoint,
    PositionFovTask,
    SphereTask,
    ur5,
)

TOLERANCE_M = 1e-3
ROBOT = ur5()
DT_S = 1.0 / 125.0


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
@given(
    q0=st.lists(st.floats(-math.pi, math.pi), min_size=6, max_size=6),
    goal=st.lists(st.floats(-0.6, 0.6), min_size=3, max_size=3),
    offset=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    distance=st.floats(0.12, 0.3),
    column=st.booleans(),
    link=st.sampled_from([6, 4, 3]),
)
def test_high_priority_set_task_stays_valid(
    q0: list[float],
    goal: list[float],
    offset: list[float],
    distance: float,
    column: bool,
    link: int,
) -> None:
    q = np.array(q0)
    state = ArmState.compute(ROBOT, q)
    point = LinkPoint(link)
    p = state.point_position(point)
    direction = np.array(offset) + np.array([1e-3, 0.0, 0.0])
    direction /= np.linalg.norm(direction)
    # Place the obstacle between the watched point and the goal side, start outside R_s.
    radius = 0.1
    if column:
        helper = [0.0, 0.0, 1.0] if abs(direction[2]) < 0.9 else [1.0, 0.0, 0.0]
        axis = np.cross(direction, helper)
        axis /= np.linalg.norm(axis)  # perpendicular to direction: the gap is `distance`
        obstacle: ColumnTask | SphereTask = ColumnTask(
            p + distance * direction, axis, radius_m=radius, point=point
        )
    else:
        obstacle = SphereTask(p + distance * direction, radius_m=radius, point=point)
    assume(obstacle.value(state) >= radius)
    controller = ArmController(
        ROBOT,
        [obstacle, PositionFovTask(goal, [1, 0, 0], gain=0.8)],
        band=5e-3,
        speed_limits_rps=UR5_JOINT_SPEED_LIMITS_RPS,
    )
    lowest = np.inf
    for _ in range(150):
        q = q + controller.step(q).q_dot * DT_S
        lowest = min(lowest, obstacle.value(ArmState.compute(ROBOT, q)))
    assert lowest >= radius - TOLERANCE_M
