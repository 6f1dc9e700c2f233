"""Property: a high-priority set-based task that starts valid stays valid (up to tolerance).

The obstacle (a sphere or an infinite column of radius 10 cm) is put on the straight path
from the end effector to the goal, a few centimetres ahead, so that every example reaches the
boundary and freezes; the gain ranges from the paper's 0.4/s to 20/s, where one 8 ms step
moves the end effector further than the 5 mm band and only the one-step prediction of the
discrete tangent cone (``dt_s``) freezes the task in time.

The documented tolerance: the task can cross its bound only by the second-order drift of one
sample (the prediction is linear), far below 1 mm at 125 Hz with the UR5's speed limits.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from setbased.arm import ArmController, ArmState, ColumnTask, PositionFovTask, SphereTask, ur5

from .conftest import Q0

TOLERANCE_M = 1e-3
RADIUS_M = 0.1
ROBOT = ur5()
DT_S = 1.0 / 125.0
STEPS = 150


def _unit(v: np.ndarray) -> np.ndarray:
    out: np.ndarray = v / np.linalg.norm(v)
    return out


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
@given(
    dq=st.lists(st.floats(-0.4, 0.4), min_size=6, max_size=6),
    heading=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    side=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    gap_m=st.floats(0.01, 0.05),
    miss_m=st.floats(0.0, 0.04),
    beyond_m=st.floats(0.02, 0.2),
    gain_per_s=st.one_of(st.floats(0.4, 2.0), st.floats(2.0, 20.0)),
    column=st.booleans(),
)
def test_high_priority_set_task_stays_valid(
    dq: list[float],
    heading: list[float],
    side: list[float],
    gap_m: float,
    miss_m: float,
    beyond_m: float,
    gain_per_s: float,
    column: bool,
) -> None:
    q = Q0 + np.array(dq)
    p = ArmState.compute(ROBOT, q).ee_position
    u = _unit(np.array(heading) + np.array([1e-3, 0.0, 0.0]))  # straight path p -> goal
    lateral = np.array(side) + np.array([0.0, 1e-3, 1e-3])
    lateral = _unit(lateral - (lateral @ u) * u)  # a sideways miss, so no exact saddle
    ahead = RADIUS_M + gap_m
    goal = p + (ahead + RADIUS_M + beyond_m) * u  # past the obstacle, outside it
    centre = p + ahead * u + miss_m * lateral
    obstacle: ColumnTask | SphereTask
    if column:
        axis = np.cross(u, lateral)  # perpendicular to the path: the column blocks it
        obstacle = ColumnTask(centre, axis, radius_m=RADIUS_M)
    else:
        obstacle = SphereTask(centre, radius_m=RADIUS_M)
    assume(obstacle.value(ArmState.compute(ROBOT, q)) > RADIUS_M + 0.005)
    controller = ArmController(
        ROBOT,
        [obstacle, PositionFovTask(goal, [1, 0, 0], gain=gain_per_s)],
        band=5e-3,
        dt_s=DT_S,  # speed limits: the UR5's pi rad/s (the default)
    )
    lowest = np.inf
    frozen_steps = 0
    for _ in range(STEPS):
        step = controller.compute(q)
        frozen_steps += int(step.frozen[0])
        q = q + step.q_dot * DT_S
        lowest = min(lowest, obstacle.value(ArmState.compute(ROBOT, q)))
    assert frozen_steps >= 1  # the boundary was reached
    assert lowest >= RADIUS_M - TOLERANCE_M
